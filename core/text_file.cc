#include "core/text_file.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace hb {

namespace fs = std::filesystem;

std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) HB_THROW(path, ": no such file");
  if (fs::is_directory(path, ec)) HB_THROW(path, ": is a directory, expected a file");
  // A device or a pipe (/dev/zero, /dev/stdin) could be read forever.
  if (!fs::is_regular_file(path, ec))
    HB_THROW(path, ": is not a regular file (a device, pipe or socket); expected a file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxTextFileBytes)
    HB_THROW(path, ": ", size, " bytes; text inputs are at most ", kMaxTextFileBytes,
             " bytes (is it the right file?)");
  std::ifstream in(path, std::ios::binary);
  if (!in) HB_THROW(path, ": cannot open it for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) HB_THROW(path, ": read error");
  return ss.str();
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    HB_THROW(path, ": cannot write: directory ", dir.string(), " does not exist");
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = mkstemp(tmpl.data());
  if (fd < 0) HB_THROW(path, ": cannot create a temporary file in ", dir.string());
  FILE* f = fdopen(fd, "wb");
  bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  ok = f && std::fflush(f) == 0 && ok;
  if (f) ok = std::fclose(f) == 0 && ok;
  else close(fd);
  if (!ok || std::rename(tmpl.c_str(), path.c_str()) != 0) {
    std::remove(tmpl.c_str());
    HB_THROW(path, ": cannot write it");
  }
}

}  // namespace hb
