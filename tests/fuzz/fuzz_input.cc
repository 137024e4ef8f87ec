#include "tests/fuzz/fuzz_input.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace hb::fuzz {

namespace fs = std::filesystem;

const std::string& WorkDir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    const fs::path root = (tmp && *tmp) ? fs::path(tmp) : fs::path("/tmp");
    const fs::path d = root / ("handbench-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d.string();
  }();
  return dir;
}

std::string WriteInput(const uint8_t* data, size_t size, const std::string& relative_path) {
  const fs::path path = fs::path(WorkDir()) / relative_path;
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path.string();
}

int ExpectOnlyHbErrors(const std::function<void()>& read) {
  try {
    read();
  } catch (const Error&) {
    // The documented answer to bad input.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reader let a non-hb::Error exception escape: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "reader let an exception of unknown type escape\n");
    std::abort();
  }
  return 0;
}

}  // namespace hb::fuzz
