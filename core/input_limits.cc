#include "core/input_limits.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <new>
#include <stdexcept>

#include "core/error.h"

namespace hb {

std::optional<int64_t> ParseInteger(std::string_view text, int64_t lo, int64_t hi) {
  if (text.empty() || text.size() > 40) return std::nullopt;
  size_t i = (text[0] == '+' || text[0] == '-') ? 1 : 0;
  if (i == text.size()) return std::nullopt;
  for (size_t k = i; k < text.size(); ++k)
    if (text[k] < '0' || text[k] > '9') return std::nullopt;
  const std::string s(text);
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (errno == ERANGE || end != s.c_str() + s.size()) return std::nullopt;
  if (v < lo || v > hi) return std::nullopt;
  return static_cast<int64_t>(v);
}

int64_t ParseIntegerOrThrow(std::string_view text, int64_t lo, int64_t hi, const std::string& where,
                            const std::string& what) {
  const std::optional<int64_t> v = ParseInteger(text, lo, hi);
  if (!v)
    HB_THROW(where, " = '", text, "': expected ", what, ", a whole number in [", lo, ", ", hi, "]");
  return *v;
}

int64_t WholeNumberOrThrow(double value, int64_t lo, int64_t hi, const std::string& where,
                           const std::string& what) {
  // Compared as doubles first: casting an out-of-range double is undefined.
  if (!std::isfinite(value) || value != std::floor(value) || value < static_cast<double>(lo) ||
      value > static_cast<double>(hi))
    HB_THROW(where, " = ", value, ": expected ", what, ", a whole number in [", lo, ", ", hi, "]");
  return static_cast<int64_t>(value);
}

void NodeBudget::Take() {
  if (--left_ < 0)
    HB_THROW(source_, ": the document expands to more than ", max_,
             " nodes (YAML aliases are expanded each time they are used); refused as a "
             "resource bomb");
}

void RethrowNamingInput(const std::string& input) {
  try {
    throw;
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    HB_THROW(input, ": out of memory while reading it (the file asks for more than fits)");
  } catch (const std::exception& e) {
    HB_THROW(input, ": internal error while reading it: ", e.what());
  } catch (...) {
    HB_THROW(input, ": internal error while reading it (an unknown exception)");
  }
}

}  // namespace hb
