#include "core/resource_hash.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/trial_hash.h"

namespace hb {

namespace fs = std::filesystem;

namespace {

void AddFile(const std::string& path, StableHasher* h) {
  std::ifstream in(path, std::ios::binary);
  if (!in) HB_THROW(path, ": cannot read this file (it is hashed into the detections' key)");
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  h->AddU64(ec ? 0 : static_cast<uint64_t>(size));
  std::vector<char> buffer(1 << 16);
  uint64_t read = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize n = in.gcount();
    h->AddRaw(buffer.data(), static_cast<size_t>(n));
    read += static_cast<uint64_t>(n);
  }
  if (!in.eof()) HB_THROW(path, ": read error after ", read, " bytes");
}

uint64_t PathHash(const std::string& p) {
  StableHasher h;
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) {
    h.AddString("file");
    AddFile(p, &h);
  } else if (fs::is_directory(p, ec)) {
    h.AddString("dir");
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end(),
              [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
    for (const fs::path& f : files) {
      h.AddString(f.filename().string());
      AddFile(f.string(), &h);
    }
  } else {
    h.AddString("missing");
  }
  return h.value();
}

}  // namespace

std::string ResourceHashHex(const std::vector<std::string>& paths, ResourceHashCache* cache) {
  StableHasher h;
  h.AddString("handbench resources v1");
  h.AddU64(paths.size());
  for (const std::string& p : paths) {
    if (!cache) {
      h.AddU64(PathHash(p));
      continue;
    }
    auto it = cache->find(p);
    if (it == cache->end()) it = cache->emplace(p, PathHash(p)).first;
    h.AddU64(it->second);
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h.value()));
  return buf;
}

}  // namespace hb
