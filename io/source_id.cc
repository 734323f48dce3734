// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// IdentifySource: the parts of an input, their sizes, newest mtime and one
// XXH3-128 over them, so an archive can say which bytes it was made from.
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <xxhash.h>

#include "io/file.h"
#include "io/io.h"

namespace mcw {
namespace {

// The files a .gltf's buffers and images name beside it (data: URIs aside).
std::vector<std::string> GltfSiblings(const std::string& gltf) {
  std::vector<std::string> out;
  auto text = ReadFileToString(gltf);
  if (!text.ok()) return out;
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return out;
  for (const char* kind : {"buffers", "images"}) {
    auto list = j.find(kind);
    if (list == j.end() || !list->is_array()) continue;
    for (const auto& item : *list) {
      if (!item.is_object()) continue;
      auto uri = item.find("uri");
      if (uri == item.end() || !uri->is_string()) continue;
      const std::string u = uri->get<std::string>();
      if (u.rfind("data:", 0) == 0 || u.empty() || u.find('/') != std::string::npos || u == "." ||
          u == "..")
        continue;
      const std::string path = JoinPath(DirName(gltf), u);
      if (PathExists(path) && !IsDirectory(path)) out.push_back(path);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

StatusOr<std::vector<std::string>> FolderFiles(const std::string& dir) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return IoError(dir + ": cannot list the folder: " + ErrnoMessage(errno));
  std::vector<std::string> out;
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    const std::string path = JoinPath(dir, name);
    struct stat st;
    if (::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode)) out.push_back(path);
  }
  ::closedir(d);
  std::sort(out.begin(), out.end());
  return out;
}

// Name, size and bytes of one part into the hash.
Status HashPart(const std::string& path, XXH3_state_t* state, SourceIdentity* id) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return IoError(path + ": cannot read: " + ErrnoMessage(errno));
  struct stat st;
  if (::fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
    std::fclose(f);
    return BadInputError(path + ": not a regular file");
  }
  const std::string name = BaseName(path);
  const uint64_t name_size = name.size(), size = uint64_t(st.st_size);
  XXH3_128bits_update(state, &name_size, sizeof name_size);
  XXH3_128bits_update(state, name.data(), name.size());
  XXH3_128bits_update(state, &size, sizeof size);
  std::vector<char> buf(1 << 20);
  uint64_t read = 0;
  for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), f)) > 0;) {
    XXH3_128bits_update(state, buf.data(), n);
    read += n;
  }
  const bool err = std::ferror(f);
  std::fclose(f);
  if (err) return IoError(path + ": read error: " + ErrnoMessage(errno));
  if (read != size) return UnavailableError(path + ": changed while it was read");
  id->bytes += size;
  id->mtime_ns =
      std::max<int64_t>(id->mtime_ns, int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec);
  id->parts.push_back(path);
  return Status::Ok();
}

}  // namespace

StatusOr<SourceIdentity> IdentifySource(const std::string& input, const OpenOptions& options) {
  SourceIdentity id;
  std::vector<std::string> parts;
  if (IsDirectory(input)) {
    id.kind = "obj-frames";
    id.name = BaseName(input);
    MCW_ASSIGN_OR_RETURN(parts, FolderFiles(input));
  } else {
    const std::string ext = Extension(input);
    id.name = BaseName(StripExtension(input));
    parts.push_back(input);
    if (ext == ".pc2" || ext == ".mdd") {
      id.kind = ext.substr(1);
      std::string mesh = options.mesh_path;
      if (mesh.empty()) mesh = FindSibling(StripExtension(input), ".obj");
      if (!mesh.empty()) parts.push_back(mesh);
    } else if (ext == ".glb") {
      id.kind = "glb";
    } else if (ext == ".gltf") {
      id.kind = "gltf";
      for (const std::string& p : GltfSiblings(input)) parts.push_back(p);
    } else {
      id.kind = ext.empty() ? "unknown" : ext.substr(1);
    }
  }
  XXH3_state_t* state = XXH3_createState();
  if (!state) return UnavailableError("XXH3: out of memory");
  XXH3_128bits_reset(state);
  Status s = Status::Ok();
  for (const std::string& p : parts) {
    s = HashPart(p, state, &id);
    if (!s.ok()) break;
  }
  const XXH128_hash_t h = XXH3_128bits_digest(state);
  XXH3_freeState(state);
  MCW_RETURN_IF_ERROR(s);
  char hex[33];
  std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  id.xxh3_128 = hex;
  return id;
}

}  // namespace mcw
