#include "core/text_file.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"

namespace hb {

namespace fs = std::filesystem;

std::string ReadTextFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) HB_THROW(path, ": no such file");
  if (fs::is_directory(status)) HB_THROW(path, ": is a directory, expected a file");
  // A device or a pipe (/dev/zero, /dev/stdin) could be read forever.
  if (!fs::is_regular_file(status))
    HB_THROW(path, ": is not a regular file (a device, pipe or socket); expected a file");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > kMaxTextFileBytes)
    HB_THROW(path, ": ", size, " bytes; text inputs are at most ", kMaxTextFileBytes,
             " bytes (is it the right file?)");
  std::ifstream in(path, std::ios::binary);
  if (!in) HB_THROW(path, ": cannot open it for reading");
  // Read straight into the string at the size the file has; a file that
  // grew meanwhile is read on to its end, within the same bound.
  std::string text(ec ? 0 : static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<size_t>(in.gcount()));
  if (in.bad()) HB_THROW(path, ": read error");
  char chunk[65536];
  while (in) {
    in.read(chunk, sizeof chunk);
    if (in.gcount() <= 0) break;
    text.append(chunk, static_cast<size_t>(in.gcount()));
    if (text.size() > kMaxTextFileBytes)
      HB_THROW(path, ": more than ", kMaxTextFileBytes,
               " bytes; text inputs are at most that (is it the right file?)");
  }
  if (in.bad()) HB_THROW(path, ": read error");
  return text;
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
