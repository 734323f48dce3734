// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "service/daemon/archiver.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <map>
#include <mutex>
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "io/alembic_plan.h"
#include "io/file.h"
#include "service/cli/json.h"

namespace mcw::daemon {

double MonotonicSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

// The report fields of an archive made by an earlier run (kept, not
// re-encoded): what its header and index tell.
EncodeStats StatsOfArchive(const std::string& path) {
  EncodeStats st;
  auto info = ReadInfo(path);
  if (info.ok()) {
    st.vertices = info->vertices;
    st.frames = info->frames;
    st.sizes = info->sizes;
    st.bpvf_total = info->bpvf_total;
    st.bpvf_geometry = info->bpvf_geometry;
  }
  return st;
}

constexpr const char* kWorkDir = ".mcwd";
// Suffix of a lock being made (see MakeWorkDir): ".ID.lock-new".
constexpr const char* kFreshLock = ".lock-new";

bool Ignored(const std::string& name) {
  if (name.empty() || name[0] == '.') return true;
  auto ends = [&](const char* s) {
    const size_t n = std::strlen(s);
    return name.size() >= n && name.compare(name.size() - n, n, s) == 0;
  };
  return ends(".tmp") || ends(".partial") || name == "done" || name == "failed";
}

// What an entry that is not a regular file is, for a reason message.
std::string Describe(const std::string& path, const struct stat& st) {
  if (S_ISLNK(st.st_mode)) {
    char target[4096];
    const ssize_t n = ::readlink(path.c_str(), target, sizeof target - 1);
    return path + ": a symbolic link" +
           (n > 0 ? " (to " + std::string(target, size_t(n)) + ")" : std::string()) +
           ", not a regular file: links are never followed";
  }
  const char* what = S_ISFIFO(st.st_mode)   ? "a FIFO (named pipe)"
                     : S_ISCHR(st.st_mode)  ? "a character device"
                     : S_ISBLK(st.st_mode)  ? "a block device"
                     : S_ISSOCK(st.st_mode) ? "a socket"
                     : S_ISDIR(st.st_mode)  ? "a folder"
                                            : "not a regular file";
  return path + ": " + what + ", not a regular file: never opened";
}

void AddSignature(const struct stat& st, uint64_t* bytes, std::string* sig) {
  *bytes += uint64_t(st.st_size);
  *sig += std::to_string(st.st_size) + "@" + std::to_string(st.st_mtim.tv_sec) + "." +
          std::to_string(st.st_mtim.tv_nsec) + ";";
}

// Size and mtime of a file, or of a folder's entries (one level), never
// following a link (lstat). Where the part, or an entry of the folder, is
// not a regular file (or a folder where one is allowed), *bad says what it
// is. False when the part is missing.
bool Stat(const std::string& path, bool folder, uint64_t* bytes, std::string* sig,
          std::string* bad) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return false;
  if (S_ISREG(st.st_mode) && !folder) {
    AddSignature(st, bytes, sig);
    return true;
  }
  if (!S_ISDIR(st.st_mode) || !folder) {
    AddSignature(st, bytes, sig);
    if (bad->empty()) *bad = Describe(path, st);
    return true;
  }
  DIR* d = ::opendir(path.c_str());
  if (!d) return false;
  std::vector<std::string> names;
  while (dirent* e = ::readdir(d))
    if (e->d_name[0] != '.') names.push_back(e->d_name);
  ::closedir(d);
  std::sort(names.begin(), names.end());
  *sig += "[" + std::to_string(names.size()) + "]";
  for (const std::string& n : names) {
    const std::string p = JoinPath(path, n);
    struct stat e;
    if (::lstat(p.c_str(), &e) != 0) continue;
    AddSignature(e, bytes, sig);
    if (!S_ISREG(e.st_mode) && !S_ISDIR(e.st_mode) && bad->empty()) *bad = Describe(p, e);
  }
  return true;
}

// A folder mcwd moves files into (done/, failed/), opened without following
// a link: a link there would make mcwd write wherever it points. With
// create, a missing folder is made; without, a missing one gives -1.
StatusOr<int> OpenOwnFolder(const std::string& path, bool create) {
  if (create) ::mkdir(path.c_str(), 0755);
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT && !create) return -1;
    return IoError(path + ": " + ErrnoMessage(errno));
  }
  if (S_ISLNK(st.st_mode)) {
    return IoError(path +
                   ": a symbolic link: mcwd never writes through a link (make it a real folder)");
  }
  if (!S_ISDIR(st.st_mode)) return IoError(path + ": not a folder");
  const int fd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return IoError(path + ": " + ErrnoMessage(errno));
  return fd;
}

// A whole small regular file, opened without following a link and without
// blocking (a FIFO swapped in after the check is never waited on).
StatusOr<std::string> ReadRegularFile(const std::string& path, uint64_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return IoError(path + ": " + ErrnoMessage(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || uint64_t(st.st_size) > max_bytes) {
    ::close(fd);
    return BadInputError(path + ": not a regular file of at most " + std::to_string(max_bytes) +
                         " bytes");
  }
  std::string text(size_t(st.st_size), '\0');
  size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n <= 0) break;
    got += size_t(n);
  }
  ::close(fd);
  text.resize(got);
  return text;
}

std::string Now8601() {
  const std::time_t t = std::time(nullptr);
  std::tm tm;
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

bool SameInode(const std::string& a, const std::string& b) {
  struct stat x, y;
  return ::lstat(a.c_str(), &x) == 0 && ::lstat(b.c_str(), &y) == 0 && x.st_dev == y.st_dev &&
         x.st_ino == y.st_ino;
}

// This host's name as it appears in temporaries ('-' kept; '/' and
// control characters, which cannot be in a file name, become '_').
const std::string& HostName() {
  static const std::string host = [] {
    char h[65] = {};
    ::gethostname(h, sizeof h - 1);
    std::string s = h[0] ? h : "localhost";
    for (char& c : s)
      if (c == '/' || uint8_t(c) < 0x20) c = '_';
    return s;
  }();
  return host;
}

// The temporary name mcwd writes `name` under: ".NAME.tmp-HOST-PID-N",
// NAME cut to 120 bytes so that any name that fits has a temporary that
// fits, and HOST so that an instance on another host of a shared folder
// can tell it is not its own.
std::string TempName(const std::string& name) {
  static std::atomic<unsigned> counter{0};
  return "." + name.substr(0, 120) + ".tmp-" + HostName() + "-" + std::to_string(::getpid()) + "-" +
         std::to_string(counter.fetch_add(1));
}

// `name`, or where name + a suffix of `suffix` bytes would be longer than
// a file name may be (255), its first 200 bytes, '~' and a hash of it.
std::string Fit(const std::string& name, size_t suffix) {
  if (name.size() + suffix <= 255) return name;
  char h[20];
  std::snprintf(h, sizeof h, "~%016zx", std::hash<std::string>{}(name));
  return name.substr(0, 200) + h;
}

// rename() into an open folder that never replaces: on a clash, NAME.1,
// NAME.2, ... instead.
Status MoveNoClobber(const std::string& from, int dir_fd, const std::string& dir,
                     const std::string& name) {
  for (int k = 0; k < 1000; ++k) {
    const std::string to = k == 0 ? name : name + "." + std::to_string(k);
    if (::renameat2(AT_FDCWD, from.c_str(), dir_fd, to.c_str(), RENAME_NOREPLACE) == 0)
      return Status::Ok();
    if (errno != EEXIST)
      return IoError(from + " -> " + JoinPath(dir, to) + ": " + ErrnoMessage(errno));
    if (SameInode(from, JoinPath(dir, to))) {  // a shared buffer already moved by its other user
      ::unlink(from.c_str());
      return Status::Ok();
    }
  }
  return IoError(from + ": no free name in " + dir);
}

// Writes a small file into an open folder (temporary, fsync, rename, fsync
// of the folder).
// of the folder). Without replace, an existing NAME is kept and the call
// fails with kInvalidArgument.
Status WriteFileAt(int dir_fd, const std::string& dir, const std::string& name,
                   const std::string& text, bool replace = true) {
  const std::string tmp = TempName(name);
  const int fd =
      ::openat(dir_fd, tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) return IoError(JoinPath(dir, tmp) + ": " + ErrnoMessage(errno));
  const bool ok = ::write(fd, text.data(), text.size()) == ssize_t(text.size()) && ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok ||
      ::renameat2(dir_fd, tmp.c_str(), dir_fd, name.c_str(), replace ? 0 : RENAME_NOREPLACE) != 0) {
    const int e = ok ? errno : err;
    ::unlinkat(dir_fd, tmp.c_str(), 0);
    if (e == EEXIST) return InvalidArgumentError(JoinPath(dir, name) + ": exists (kept)");
    return IoError(JoinPath(dir, name) + ": " + ErrnoMessage(e));
  }
  ::fsync(dir_fd);
  return Status::Ok();
}

bool Exists(int dir_fd, const std::string& name) {
  struct stat st;
  return ::fstatat(dir_fd, name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 || errno != ENOENT;
}

// NAME, NAME.2, NAME.3, ...: the k-th name an input of this NAME gets.
std::string Numbered(const std::string& name, int k) {
  return k == 1 ? name : name + "." + std::to_string(k);
}

// Moves parts from `work` into the open folder `dir_fd` (named dir) when
// `sub` is empty, else into its subfolder `sub` (made if missing).
// Returns where they went.
StatusOr<std::string> MoveParts(const std::vector<std::string>& parts, const std::string& work,
                                int dir_fd, const std::string& dir, const std::string& sub,
                                std::vector<std::string>* errors) {
  int fd = dir_fd;
  std::string where = dir;
  if (!sub.empty()) {
    if (::mkdirat(dir_fd, sub.c_str(), 0755) != 0 && errno != EEXIST)
      return IoError(JoinPath(dir, sub) + ": " + ErrnoMessage(errno));
    fd = ::openat(dir_fd, sub.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return IoError(JoinPath(dir, sub) + ": " + ErrnoMessage(errno));
    where = JoinPath(dir, sub);
  }
  for (const std::string& p : parts) {
    Status s = MoveNoClobber(JoinPath(work, p), fd, where, p);
    if (!s.ok()) errors->push_back(s.ToString());
  }
  ::fsync(fd);
  if (fd != dir_fd) {
    ::close(fd);
    ::fsync(dir_fd);
  }
  return where;
}

// The working folder's journal: what the folder holds and what is being
// done with it, written (temporary, fsync, rename) before each step that
// moves or deletes anything, so that whoever recovers the folder after a
// kill finishes or undoes that step:
//   claim       parts are being renamed in from IN: all go back;
//   encode      targets (archive names, reserved) are being made: if every
//               one is there and verifies, the input is archived, else the
//               dead instance's ones are removed and the parts go back;
//   archive     archives and reports are in place: what is left moves to
//               done/[dest/] (or is deleted: del);
//   quarantine  what is left moves to failed/[dest/], then the reason;
//   return      what is left goes back to IN.
constexpr const char* kJournal = ".journal";

struct Journal {
  std::string phase, primary;
  std::vector<std::string> parts;
  std::vector<Target> targets;
  std::string dest;          // archive, quarantine: the subfolder ("" = none)
  bool del = false;          // archive: delete instead of moving to done/
  std::string reason, text;  // quarantine: the reason's name and contents
};

Status WriteJournal(const std::string& work, const Journal& j) {
  const int fd = ::open(work.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return IoError(work + ": " + ErrnoMessage(errno));
  nlohmann::json t = nlohmann::json::array();
  for (const Target& x : j.targets)
    t.push_back({{"stem", x.stem}, {"clip", x.clip}, {"first", x.first_choice}});
  nlohmann::json o = {{"phase", j.phase},   {"primary", j.primary}, {"parts", j.parts},
                      {"targets", t},       {"dest", j.dest},       {"del", j.del},
                      {"reason", j.reason}, {"text", j.text}};
  Status s = WriteFileAt(fd, work, kJournal,
                         o.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  ::close(fd);
  return s;
}

Journal ReadJournal(const std::string& work) {
  Journal j;
  auto text = ReadRegularFile(JoinPath(work, kJournal), 1 << 20);
  if (!text.ok()) return j;
  const nlohmann::json o = nlohmann::json::parse(*text, nullptr, false);
  auto str = [&](const char* k) {
    return o.contains(k) && o[k].is_string() ? o[k].get<std::string>() : std::string();
  };
  if (!o.is_object()) return j;
  if (o.contains("targets") && o["targets"].is_array()) {
    for (const auto& t : o["targets"]) {
      if (!t.is_object() || !t.contains("stem") || !t["stem"].is_string() || !t.contains("clip") ||
          !t["clip"].is_string()) {
        return Journal();
      }
      j.targets.push_back(
          {t["clip"].get<std::string>(), t["stem"].get<std::string>(), t.value("first", true)});
    }
  }
  if (o.contains("parts") && o["parts"].is_array()) {
    for (const auto& p : o["parts"])
      if (p.is_string()) j.parts.push_back(p.get<std::string>());
  }
  j.phase = str("phase");
  j.primary = str("primary");
  j.dest = str("dest");
  j.reason = str("reason");
  j.text = str("text");
  j.del = o.value("del", false);
  return j;
}

// The entries of a working folder but its journal.
std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> names;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d)) {
      const std::string n = e->d_name;
      if (n != "." && n != ".." && n != kJournal &&
          n.rfind(std::string(".") + kJournal + ".tmp-", 0) != 0) {
        names.push_back(n);
      }
    }
    ::closedir(d);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The animation names of a .glb or .gltf (empty when it has none or cannot
// be read: the baker then says why), read without following a link.
std::vector<std::string> ClipNames(const std::string& path) {
  std::vector<std::string> names;
  std::string json;
  if (Extension(path) == ".gltf") {
    auto t = ReadRegularFile(path, 64u << 20);
    if (!t.ok()) return names;
    json = *t;
  } else {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return names;
    uint8_t h[20];
    uint32_t len = 0;
    if (::pread(fd, h, 20, 0) == 20 && std::memcmp(h, "glTF", 4) == 0 &&
        std::memcmp(h + 16, "JSON", 4) == 0) {
      std::memcpy(&len, h + 12, 4);
      if (len <= (64u << 20)) {
        json.resize(len);
        if (::pread(fd, json.data(), len, 20) != ssize_t(len)) json.clear();
      }
    }
    ::close(fd);
  }
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
  if (!j.is_object() || !j.contains("animations") || !j["animations"].is_array()) return names;
  for (const auto& a : j["animations"]) {
    names.push_back(a.is_object() && a.contains("name") && a["name"].is_string()
                        ? a["name"].get<std::string>()
                        : "");
  }
  return names;
}

// A clip name as part of a file name (io: ClipFileName).
std::string FileSafe(const std::string& clip, size_t index) { return ClipFileName(clip, index); }

void RemoveTree(const std::string& path) {
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0) return;
  if (S_ISDIR(st.st_mode)) {
    if (DIR* d = ::opendir(path.c_str())) {
      while (dirent* e = ::readdir(d)) {
        const std::string n = e->d_name;
        if (n != "." && n != "..") RemoveTree(JoinPath(path, n));
      }
      ::closedir(d);
    }
    ::rmdir(path.c_str());
  } else {
    ::unlink(path.c_str());
  }
}

void SyncDir(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

bool IsDataError(StatusCode c) {
  return c == StatusCode::kBadInput || c == StatusCode::kTruncated || c == StatusCode::kCorrupt ||
         c == StatusCode::kInvalidArgument;
}

// "a%20b.bin" -> "a b.bin" (glTF URIs are percent-encoded).
std::string PercentDecode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(uint8_t(s[i + 1])) &&
        std::isxdigit(uint8_t(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

bool IsInputExtension(const std::string& ext) {
  return ext == ".pc2" || ext == ".mdd" || ext == ".obj" || ext == ".glb" || ext == ".gltf" ||
         ext == ".abc" || ext == ".done";
}

// The files a .gltf refers to (buffers and images outside the JSON), as
// names in its folder: they are claimed, archived and moved with it, and
// the input is complete only once they are all there. A URI must name a
// plain file beside the .gltf once percent-decoded: no '/', no '..', no
// hidden or temporary file, not done/ or failed/, not a file with an
// input's extension (another input's part); anything else makes *bad say
// which URI and why (the .gltf is then quarantined alone). data: URIs add
// nothing. Parsed once per size and mtime of the file.
struct GltfRefs {
  std::vector<std::string> parts;
  std::string bad;
};

GltfRefs GltfResources(const std::string& path, const std::string& signature) {
  static std::mutex mu;
  static std::map<std::string, std::pair<std::string, GltfRefs>> cache;
  std::lock_guard<std::mutex> lock(mu);
  if (cache.size() > 4096) cache.clear();  // a long-running daemon sees many names come and go
  auto it = cache.find(path);
  if (it != cache.end() && it->second.first == signature) return it->second.second;
  GltfRefs refs;
  auto text = ReadRegularFile(path, 64u << 20);
  if (text.ok()) {
    const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
    for (const char* key : {"buffers", "images"}) {
      if (!j.is_object() || !j.contains(key) || !j[key].is_array()) continue;
      for (const auto& e : j[key]) {
        if (!e.is_object() || !e.contains("uri") || !e["uri"].is_string()) continue;
        const std::string raw = e["uri"].get<std::string>();
        if (raw.rfind("data:", 0) == 0) continue;
        const std::string uri = PercentDecode(raw);
        const char* why = nullptr;
        if (uri.empty()) {
          why = "is empty";
        } else if (uri.find('/') != std::string::npos || uri.find('\\') != std::string::npos ||
                   uri == "." || uri == ".." || uri.find('\0') != std::string::npos) {
          why = "is a path, not a file name beside the .gltf";
        } else if (uri == "done" || uri == "failed") {
          why = "names mcwd's done/ or failed/ folder";
        } else if (Ignored(uri)) {
          why = "names a hidden or temporary file";
        } else if (IsInputExtension(Extension(uri))) {
          why = "names a file of another input (.pc2 .mdd .obj .glb .gltf .abc .done)";
        }
        if (why) {
          if (refs.bad.empty()) {
            refs.bad = path + ": " + key + " URI '" + uri + "'" +
                       (raw != uri ? " (written '" + raw + "')" : "") + " " + why + ": not claimed";
          }
          continue;
        }
        if (std::find(refs.parts.begin(), refs.parts.end(), uri) == refs.parts.end())
          refs.parts.push_back(uri);
      }
    }
  }
  cache[path] = {signature, refs};
  return refs;
}

// True when a .gltf of `dir` other than `self` names `resource`: it must
// then stay in `dir` for that one (the claimer takes a copy).
bool SharedWithOthers(const std::string& dir, const std::string& self,
                      const std::string& resource) {
  DIR* d = ::opendir(dir.c_str());
  if (!d) return false;
  bool shared = false;
  while (dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    struct stat st;
    if (shared || n == self || Ignored(n) || Extension(n) != ".gltf") continue;
    if (::fstatat(::dirfd(d), n.c_str(), &st, AT_SYMLINK_NOFOLLOW) != 0 || !S_ISREG(st.st_mode))
      continue;
    uint64_t bytes = 0;
    std::string sig;
    AddSignature(st, &bytes, &sig);
    const GltfRefs refs = GltfResources(JoinPath(dir, n), sig);
    shared = std::find(refs.parts.begin(), refs.parts.end(), resource) != refs.parts.end();
  }
  ::closedir(d);
  return shared;
}

// A second name for a file (a hard link), or a copy where linking is
// refused (another file system, protected_hardlinks); never follows a link.
bool LinkOrCopy(const std::string& from, const std::string& to) {
  if (::link(from.c_str(), to.c_str()) == 0) return true;
  if (errno == EEXIST) return false;
  const int in = ::open(from.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  if (in < 0) return false;
  struct stat st;
  const int out =
      ::fstat(in, &st) == 0 && S_ISREG(st.st_mode)
          ? ::open(to.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644)
          : -1;
  bool ok = out >= 0;
  char buf[1 << 16];
  for (ssize_t n; ok && (n = ::read(in, buf, sizeof buf)) != 0;)
    ok = n > 0 && ::write(out, buf, size_t(n)) == n;
  ok = ok && ::fsync(out) == 0;
  ::close(in);
  if (out >= 0) ::close(out);
  if (!ok && out >= 0) ::unlink(to.c_str());
  return ok;
}

// Same bytes (a copy taken of a shared buffer).
bool SameBytes(const std::string& a, const std::string& b) {
  if (SameInode(a, b)) return true;
  auto x = ReadRegularFile(a, 1ull << 32), y = ReadRegularFile(b, 1ull << 32);
  return x.ok() && y.ok() && *x == *y;
}

// Creates `lock` locked by the returned descriptor. The file is made and
// locked under the name `fresh`, which recovery does not take for a working
// folder's lock, then renamed: another instance starting at the same moment
// never finds a working folder's lock unlocked (it would take it for a dead
// instance's, lock it first, and this one could not start). Returns -1 when
// another instance's recovery took `fresh` between its creation and its
// lock (RemoveFreshLocks): try again under another name.
StatusOr<int> CreateLock(const std::string& fresh, const std::string& lock) {
  const int fd = ::open(fresh.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0)
    return IoError(fresh + ": cannot create the working folder's lock: " + ErrnoMessage(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    if (err == EWOULDBLOCK) return -1;  // being removed by the other instance
    ::unlink(fresh.c_str());
    return IoError(fresh + ": cannot lock the working folder's lock: " + ErrnoMessage(err));
  }
  if (::renameat2(AT_FDCWD, fresh.c_str(), AT_FDCWD, lock.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err != ENOENT) ::unlink(fresh.c_str());
    ::close(fd);
    if (err == ENOENT) return -1;  // removed before this lock was taken
    return IoError(lock + ": cannot create the working folder's lock: " + ErrnoMessage(err));
  }
  return fd;
}

// Removes the locks in `base` that an instance made and never renamed to
// their own name (it was killed in between: see CreateLock), when no one
// holds them. An instance that has made one and not yet locked it tries
// again under another name.
void RemoveFreshLocks(const std::string& base, const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    const std::string path = JoinPath(base, n);
    const int fd = ::open(path.c_str(), O_RDWR | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat st;
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && ::flock(fd, LOCK_EX | LOCK_NB) == 0)
      ::unlink(path.c_str());
    ::close(fd);
  }
}

}  // namespace

std::vector<Input> ScanFolder(const std::string& dir) {
  // Every entry by its own type (lstat): a link is a link, whatever it names.
  std::map<std::string, mode_t> names;
  if (DIR* d = ::opendir(dir.c_str())) {
    while (dirent* e = ::readdir(d)) {
      struct stat st;
      if (!Ignored(e->d_name) && ::fstatat(::dirfd(d), e->d_name, &st, AT_SYMLINK_NOFOLLOW) == 0) {
        names[e->d_name] = st.st_mode;
      }
    }
    ::closedir(d);
  }
  auto is_file = [&](const std::string& n) {
    auto it = names.find(n);
    return it != names.end() && S_ISREG(it->second);
  };
  auto is_dir = [&](const std::string& n) {
    auto it = names.find(n);
    return it != names.end() && S_ISDIR(it->second);
  };
  // The mesh beside a cache: BASE.obj, or the one BASE.OBJ / BASE.Obj ... (the
  // extension's case does not matter, as in FindSibling).
  auto mesh_of = [&](const std::string& base) -> std::string {
    if (is_file(base + ".obj")) return base + ".obj";
    std::string found;
    int matches = 0;
    for (auto it = names.lower_bound(base);
         it != names.end() && it->first.compare(0, base.size(), base) == 0; ++it) {
      if (IsSiblingName(it->first, base, ".obj") && S_ISREG(it->second)) {
        found = it->first;
        ++matches;
      }
    }
    return matches == 1 ? found : std::string();
  };
  std::vector<Input> out;
  for (const auto& [n, mode] : names) {
    const std::string ext = Extension(n), base = n.substr(0, n.size() - ext.size());
    const bool input_ext = ext == ".pc2" || ext == ".mdd" || ext == ".obj" || ext == ".glb" ||
                           ext == ".gltf" || ext == ".abc" || ext == ".done";
    Input in;
    in.name = base;
    if ((input_ext && !S_ISREG(mode) && !S_ISDIR(mode)) ||
        (!S_ISREG(mode) && !S_ISDIR(mode) && is_file(n + ".done"))) {
      // A link or a special file where an input's part is expected: it is
      // quarantined alone, unopened (its reason is NAME.EXT.reason.json).
      struct stat st;
      if (::lstat(JoinPath(dir, n).c_str(), &st) != 0) continue;
      in.name = n;
      in.parts = {n};
      in.rejected = Describe(JoinPath(dir, n), st);
      AddSignature(st, &in.bytes, &in.signature);
      out.push_back(std::move(in));
      continue;
    }
    if (!S_ISREG(mode) && !(S_ISDIR(mode) && ext.empty())) continue;
    const std::string mesh = ext == ".pc2" || ext == ".mdd" ? mesh_of(base) : std::string();
    if (!mesh.empty()) {
      in.kind = Input::kCache;
      in.parts = {n, mesh};
    } else if (ext == ".glb" || ext == ".gltf") {
      in.kind = Input::kGltf;
      in.parts = {n};
      if (ext == ".gltf") {
        uint64_t bytes = 0;
        std::string sig, bad;
        if (!Stat(JoinPath(dir, n), false, &bytes, &sig, &bad)) continue;
        const GltfRefs refs = GltfResources(JoinPath(dir, n), sig);
        for (const std::string& r : refs.parts) {
          auto f = names.find(r);
          if (f != names.end() && !S_ISREG(f->second) && refs.bad.empty()) {
            struct stat st;
            if (::lstat(JoinPath(dir, r).c_str(), &st) == 0)
              in.rejected =
                  JoinPath(dir, n) + ": URI '" + r + "': " + Describe(JoinPath(dir, r), st);
          }
        }
        if (!refs.bad.empty()) in.rejected = refs.bad;
        if (in.rejected.empty()) {
          for (const std::string& r : refs.parts) in.parts.push_back(r);
        }
      }
    } else if (ext == ".abc") {
      // An Alembic archive: one part; each mesh is one archive (Handle).
      in.kind = Input::kAlembic;
      in.parts = {n};
    } else if (ext == ".done" && is_dir(base)) {
      in.kind = Input::kObjFolder;
      in.parts = {n, base};
    } else {
      continue;
    }
    bool ok = true;
    for (const std::string& p : in.parts) {
      const bool folder = in.kind == Input::kObjFolder && p == in.parts[1];
      ok = ok && Stat(JoinPath(dir, p), folder, &in.bytes, &in.signature, &in.rejected);
    }
    if (ok) out.push_back(std::move(in));
  }
  return out;
}

std::vector<Input> GroupParts(const std::string& dir) {
  // The same rules as a scan, so what was claimed is recognised again.
  return ScanFolder(dir);
}

Archiver::Archiver(const WatchConfig& cfg, Log& log, Metrics& metrics,
                   const std::atomic<bool>& stop)
    : cfg_(cfg), log_(log), metrics_(metrics), stop_(stop) {
  if (cfg_.failed.empty()) cfg_.failed = JoinPath(cfg_.in, "failed");
}

Archiver::~Archiver() {
  if (lock_fd_ >= 0) {
    // An empty working folder goes; anything left in it is found by recovery.
    if (::rmdir(work_.c_str()) == 0) ::unlink(lock_path_.c_str());
    ::close(lock_fd_);
  }
}

Status Archiver::Start() {
  for (const std::string& d : {cfg_.in, cfg_.out})
    if (!IsDirectory(d)) return InvalidArgumentError(d + ": not a folder");
  // done/ and failed/ are never written through a link (anyone who can
  // drop files into IN could point them anywhere): such a watch does not
  // start.
  std::vector<std::string> own = {cfg_.failed};
  if (!cfg_.delete_source) own.push_back(JoinPath(cfg_.in, "done"));
  for (const std::string& d : own) {
    MCW_ASSIGN_OR_RETURN(const int fd, OpenOwnFolder(d, false));
    if (fd >= 0) ::close(fd);
  }
  MCW_RETURN_IF_ERROR(MakeWorkDir());
  RemoveStaleTemporaries();
  RecoverOrphans();
  return Status::Ok();
}

Status Archiver::MakeWorkDir() {
  const std::string base = JoinPath(cfg_.in, kWorkDir);
  ::mkdir(base.c_str(), 0755);
  std::random_device rd;
  std::string work, lock;
  int fd = -1;
  for (int attempt = 0; fd < 0; ++attempt) {
    const std::string id =
        HostName() + "-" + std::to_string(::getpid()) + "-" + std::to_string(rd() % 100000);
    work = JoinPath(base, id);
    lock = work + ".lock";
    MCW_ASSIGN_OR_RETURN(fd, CreateLock(JoinPath(base, "." + id + kFreshLock), lock));
    if (fd < 0 && attempt == 7)
      return IoError(lock + ": cannot create the working folder's lock: taken 8 times");
  }
  if (::mkdir(work.c_str(), 0755) != 0) {
    const int err = errno;
    ::unlink(lock.c_str());
    ::close(fd);
    return IoError(work + ": " + ErrnoMessage(err));
  }
  work_ = work;
  lock_path_ = lock;
  lock_fd_ = fd;
  return Status::Ok();
}

void Archiver::LeaveIfNotEmpty() {
  if (Entries(work_).empty()) return;
  const int old_fd = lock_fd_;
  const std::string old = work_;
  Status s = MakeWorkDir();
  if (!s.ok()) {
    log_.Event("error", {{"message", s.ToString()}, {"kept", old}});
    return;
  }
  log_.Event("left-for-recovery", {{"folder", old}});
  ::close(old_fd);  // its lock free: recovery (ours, or another instance's) finishes it
}

void Archiver::RemoveStaleTemporaries() {
  for (const std::string& dir : {cfg_.out, cfg_.failed}) {
    DIR* d = ::opendir(dir.c_str());
    if (!d) continue;
    while (dirent* e = ::readdir(d)) {
      const std::string n = e->d_name;
      const size_t at = n.rfind(".tmp-");
      if (n.empty() || n[0] != '.' || at == std::string::npos) continue;
      // ".NAME.tmp-HOST-PID-N" (mcwd) or ".NAME.tmp-PID-N" (mcw, older
      // mcwd: of this host). Another host's are never touched: its pid
      // means nothing here.
      const std::string tail = n.substr(at + 5);
      const size_t last = tail.rfind('-');
      if (last == std::string::npos || last == 0) continue;
      const size_t before = tail.rfind('-', last - 1);
      const std::string host = before == std::string::npos ? std::string() : tail.substr(0, before);
      const std::string pid_text =
          tail.substr(before == std::string::npos ? 0 : before + 1,
                      last - (before == std::string::npos ? 0 : before + 1));
      if (!host.empty() && host != HostName()) continue;
      char* stop = nullptr;
      const long pid = std::strtol(pid_text.c_str(), &stop, 10);
      if (pid_text.empty() || *stop != '\0' || pid <= 0) continue;
      // Temporaries of live processes (another mcwd, an mcw) are theirs.
      if (::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
      RemoveTree(JoinPath(dir, n));
      log_.Event("removed-stale-temporary", {{"path", JoinPath(dir, n)}});
    }
    ::closedir(d);
  }
}

void Archiver::RecoverOrphans() {
  const std::string base = JoinPath(cfg_.in, kWorkDir);
  DIR* d = ::opendir(base.c_str());
  if (!d) return;
  std::vector<std::string> locks, fresh;
  const std::string fresh_suffix = kFreshLock;
  while (dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > 5 && n.compare(n.size() - 5, 5, ".lock") == 0) locks.push_back(n);
    if (n.size() > fresh_suffix.size() && n[0] == '.' &&
        n.compare(n.size() - fresh_suffix.size(), fresh_suffix.size(), fresh_suffix) == 0)
      fresh.push_back(n);
  }
  ::closedir(d);
  RemoveFreshLocks(base, fresh);
  for (const std::string& l : locks) {
    const std::string lock = JoinPath(base, l), dir = lock.substr(0, lock.size() - 5);
    if (lock == lock_path_) continue;
    const int fd = ::open(lock.c_str(), O_RDWR | O_CLOEXEC);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {  // its owner is alive
      ::close(fd);
      continue;
    }
    const Journal journal = ReadJournal(dir);
    const std::string dead = BaseName(dir);
    if (!Entries(dir).empty()) {
      log_.Event("recovering",
                 {{"from", dir}, {"phase", journal.phase.empty() ? "none" : journal.phase}});
    }
    if (journal.phase == "archive") {
      FinishArchive(dir, journal.dest, journal.del);
    } else if (journal.phase == "quarantine") {
      FinishQuarantine(dir, journal.dest, journal.reason, journal.text);
    } else if (journal.phase == "encode") {
      bool recovered = false;
      for (const Input& in : GroupParts(dir)) {
        if (in.parts[0] != journal.primary || !in.rejected.empty() || journal.targets.empty())
          continue;
        // Only the archives the journal names, reserved by the dead
        // instance, can be this input's (another input's, even one that
        // decodes alike, is never taken).
        bool done = true;
        std::vector<mcw::Metrics> measured;
        for (const Target& t : journal.targets) {
          const std::string out = JoinPath(cfg_.out, t.stem + ".mcw");
          if (!done) break;
          // Kept only when it records this input's bytes and this watch's
          // settings (a restart with another config redoes it), and
          // decodes within the target.
          done = ReservedBy(t.stem) == dead && PathExists(out);
          if (done) {
            Status same = MadeFromThis(in, dir, t, out);
            if (!same.ok())
              log_.Event("redo",
                         {{"input", JoinPath(cfg_.in, in.parts[0])}, {"why", same.message()}});
            done = same.ok();
          }
          mcw::Metrics m;
          if (done) {
            auto r = OpenInput(in, dir, t.clip);
            done = r.ok() && Verify(**r, out, &m).ok();
          }
          measured.push_back(m);
        }
        if (!done) break;
        for (size_t i = 0; i < journal.targets.size(); ++i) {
          const Target& t = journal.targets[i];
          const std::string out = JoinPath(cfg_.out, t.stem + ".mcw");
          if (!PathExists(JoinPath(cfg_.out, t.stem + ".json"))) {
            // Its true errors, measured by the verification just done.
            EncodeStats st = StatsOfArchive(out);
            st.kg_percent = measured[i].kg_percent;
            st.max_error = measured[i].max_error;
            WriteReport(in, t, st, 0, 0, true).IgnoreError();
          }
        }
        log_.Event("archived", {{"input", JoinPath(cfg_.in, in.parts[0])},
                                {"output", JoinPath(cfg_.out, journal.targets[0].stem + ".mcw")},
                                {"recovered", LogValue::Bool(true)}});
        Archive(in, dir, journal.targets,
                in.kind == Input::kGltf &&
                    ClipNames(JoinPath(dir, in.parts[0])).size() > journal.targets.size());
        recovered = true;
      }
      if (!recovered) {
        // Archives of some targets only: they were the dead instance's
        // own (its reservation); the input is archived again as a whole.
        for (const Target& t : journal.targets) {
          if (ReservedBy(t.stem) != dead) continue;
          ::unlink(JoinPath(cfg_.out, t.stem + ".mcw").c_str());
          ::unlink(JoinPath(cfg_.out, t.stem + ".json").c_str());
        }
        FinishReturn(dir);
      }
    } else {
      FinishReturn(dir);  // claim, return, or no journal: back to IN
    }
    if (!Entries(dir).empty()) {  // a part could not go back (see FinishReturn): tried again later
      ::close(fd);
      continue;
    }
    ::unlink(JoinPath(dir, kJournal).c_str());
    if (DIR* w =
            ::opendir(dir.c_str())) {  // a journal's temporary, from a kill while it was written
      std::vector<std::string> tmps;
      while (dirent* e = ::readdir(w))
        if (std::string(e->d_name).rfind(std::string(".") + kJournal + ".tmp-", 0) == 0)
          tmps.push_back(e->d_name);
      ::closedir(w);
      for (const std::string& t : tmps) ::unlink(JoinPath(dir, t).c_str());
    }
    ReleaseReservations(dead);
    RemoveStaleTemporaries();  // what the dead instance was writing
    if (::rmdir(dir.c_str()) == 0 || !PathExists(dir)) ::unlink(lock.c_str());
    ::close(fd);
  }
}

StatusOr<std::string> Archiver::Reserve(const std::string& base) {
  const std::string id = BaseName(work_);
  for (int k = 1; k < 100000; ++k) {
    const std::string stem = Numbered(base, k), mark = JoinPath(cfg_.out, "." + stem + ".reserved");
    if (stem.size() + 10 > 255) {
      return BadInputError("the name '" + base + "' is " + std::to_string(base.size()) +
                           " bytes long: too long for its archive's names in " + cfg_.out + " (." +
                           (k == 1 ? std::string("NAME") : "NAME." + std::to_string(k)) +
                           ".reserved must fit in 255 bytes: at most " +
                           std::to_string(245 - (stem.size() - base.size())) + " bytes)");
    }
    auto taken = [&] {
      return PathExists(JoinPath(cfg_.out, stem + ".mcw")) ||
             PathExists(JoinPath(cfg_.out, stem + ".json"));
    };
    if (taken()) continue;
    const int fd = ::open(mark.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
      if (errno == EEXIST) continue;  // another instance is making it
      return IoError(mark + ": " + ErrnoMessage(errno));
    }
    const bool ok = ::write(fd, id.data(), id.size()) == ssize_t(id.size()) && ::fsync(fd) == 0;
    ::close(fd);
    if (!ok) {
      ::unlink(mark.c_str());
      return IoError(mark + ": cannot be written");
    }
    if (taken()) {  // finished by another instance between the check and the mark
      ::unlink(mark.c_str());
      continue;
    }
    return stem;
  }
  return IoError(JoinPath(cfg_.out, base) + ": no free archive name");
}

std::string Archiver::ReservedBy(const std::string& stem) const {
  auto t = ReadRegularFile(JoinPath(cfg_.out, "." + stem + ".reserved"), 4096);
  return t.ok() ? *t : std::string();
}

void Archiver::ReleaseReservations(const std::string& id) {
  DIR* d = ::opendir(cfg_.out.c_str());
  if (!d) return;
  std::vector<std::string> marks;
  while (dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > 10 && n[0] == '.' && n.compare(n.size() - 9, 9, ".reserved") == 0)
      marks.push_back(n);
  }
  ::closedir(d);
  for (const std::string& n : marks) {
    const std::string stem = n.substr(1, n.size() - 10);
    if (ReservedBy(stem) == id) ::unlink(JoinPath(cfg_.out, n).c_str());
  }
}

double Archiver::RetryDelay(const std::string& name) const {
  auto it = retry_.find(name);
  if (it == retry_.end()) return 0;
  return std::max(0.0, it->second.next - MonotonicSeconds());
}

std::string Archiver::InputPath(const Input& in, const std::string& dir) const {
  return JoinPath(dir, in.kind == Input::kObjFolder ? in.parts[1] : in.parts[0]);
}

OpenOptions Archiver::InputOptions(const Input& in, const std::string& dir,
                                   const std::string& clip) const {
  OpenOptions o;
  o.require_mesh = true;
  o.clip = clip;
  if (in.kind == Input::kCache) o.mesh_path = JoinPath(dir, in.parts[1]);
  return o;
}

StatusOr<std::unique_ptr<FrameReader>> Archiver::OpenInput(const Input& in, const std::string& dir,
                                                           const std::string& clip) const {
  return OpenSequence(InputPath(in, dir), InputOptions(in, dir, clip));
}

StatusOr<std::vector<std::pair<std::string, std::string>>> Archiver::ArchiveMetadata(
    const Input& in, const std::string& dir, const std::string& clip) const {
  const OpenOptions open = InputOptions(in, dir, clip);
  MCW_ASSIGN_OR_RETURN(SourceIdentity id, IdentifySource(InputPath(in, dir), open));
  return SourceMetadata(id, SettingsText(cfg_.encode, open), clip);
}

Status Archiver::MadeFromThis(const Input& in, const std::string& dir, const Target& target,
                              const std::string& mcw_path) const {
  MCW_ASSIGN_OR_RETURN(FileInfo info, ReadInfo(mcw_path));
  const OpenOptions open = InputOptions(in, dir, target.clip);
  MCW_ASSIGN_OR_RETURN(SourceIdentity id, IdentifySource(InputPath(in, dir), open));
  Status s = MatchesSource(info, id, SettingsText(cfg_.encode, open));
  return s.ok() ? s : Status(s.code(), mcw_path + ": " + s.message());
}

// Decodes the written file and checks it against the input and the target.
Status Archiver::Verify(FrameReader& original, const std::string& mcw_path,
                        mcw::Metrics* measured) const {
  auto dec = OpenMcw(mcw_path);
  if (!dec.ok()) return dec.status();
  if ((*dec)->vertex_count() != original.vertex_count() ||
      (*dec)->frame_count() != original.frame_count()) {
    return InternalError(mcw_path + ": does not hold the input's frames");
  }
  const EncodeOptions& t = cfg_.encode;
  if (t.target == TargetKind::kLossless) {
    const size_t lanes = size_t(original.vertex_count()) * 3;
    std::vector<float> a(lanes), b(lanes);
    for (uint32_t f = 0; f < original.frame_count(); ++f) {
      MCW_RETURN_IF_ERROR(original.ReadFrames(f, 1, a.data()));
      MCW_RETURN_IF_ERROR((*dec)->ReadFrames(f, 1, b.data()));
      if (std::memcmp(a.data(), b.data(), lanes * 4) != 0) {
        return InternalError(mcw_path + ": frame " + std::to_string(f) +
                             " does not decode bit-exact");
      }
    }
    return Status::Ok();
  }
  auto m = Evaluate(original, **dec);
  if (!m.ok()) return m.status();
  if (measured) *measured = *m;
  if (t.target == TargetKind::kKg && m->kg_percent > t.target_value) {
    return InternalError(mcw_path + ": decodes at KG " + std::to_string(m->kg_percent) +
                         " %, above the target");
  }
  if (t.target == TargetKind::kMaxError && m->max_error > t.target_value) {
    return InternalError(mcw_path + ": a vertex is off by " + std::to_string(m->max_error) +
                         ", above the bound");
  }
  return Status::Ok();
}

Status Archiver::EncodeAndVerify(const Input& in, const std::string& work, const Target& target,
                                 EncodeStats* st, double* verify_s) {
  const std::string out = JoinPath(cfg_.out, target.stem + ".mcw");
  MCW_ASSIGN_OR_RETURN(std::unique_ptr<FrameReader> reader, OpenInput(in, work, target.clip));
  EncodeOptions o = cfg_.encode;
  MCW_ASSIGN_OR_RETURN(o.metadata, ArchiveMetadata(in, work, target.clip));
  o.cancel = &stop_;
  o.progress = [this](const Progress&) { metrics_.Beat(); };
  // Written under a temporary that names this host (see TempName), synced,
  // renamed into place without replacing anything, the folder synced.
  const int dir_fd = ::open(cfg_.out.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) return IoError(cfg_.out + ": " + ErrnoMessage(errno));
  const std::string tmp = TempName(target.stem + ".mcw");
  const int fd =
      ::openat(dir_fd, tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    ::close(dir_fd);
    return IoError(JoinPath(cfg_.out, tmp) + ": " + ErrnoMessage(err));
  }
  std::vector<uint8_t> buf;
  buf.reserve(1 << 20);
  auto flush = [&]() -> Status {
    for (size_t at = 0; at < buf.size();) {
      const ssize_t n = ::write(fd, buf.data() + at, buf.size() - at);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0)
        return IoError(JoinPath(cfg_.out, tmp) + ": " + ErrnoMessage(n < 0 ? errno : ENOSPC));
      at += size_t(n);
    }
    buf.clear();
    return Status::Ok();
  };
  auto enc = EncodeToCallback(*reader, o, [&](const uint8_t* p, size_t n) -> Status {
    buf.insert(buf.end(), p, p + n);
    return buf.size() >= (1 << 20) ? flush() : Status::Ok();
  });
  Status w = enc.ok() ? flush() : enc.status();
  if (w.ok() && ::fsync(fd) != 0)
    w = IoError(JoinPath(cfg_.out, tmp) + ": fsync: " + ErrnoMessage(errno));
  ::close(fd);
  if (w.ok() && ::renameat2(dir_fd, tmp.c_str(), dir_fd, (target.stem + ".mcw").c_str(),
                            RENAME_NOREPLACE) != 0) {
    // EEXIST: another program made it meanwhile; tried again later under
    // the next free name.
    w = errno == EEXIST ? UnavailableError(out + ": made by another program meanwhile")
                        : IoError(out + ": " + ErrnoMessage(errno));
  }
  if (!w.ok()) ::unlinkat(dir_fd, tmp.c_str(), 0);
  if (w.ok()) ::fsync(dir_fd);
  ::close(dir_fd);
  MCW_RETURN_IF_ERROR(w);
  *st = *enc;
  const double t0 = MonotonicSeconds();
  Status v = Verify(*reader, out);
  *verify_s = MonotonicSeconds() - t0;
  if (!v.ok()) {
    ::unlink(out.c_str());  // ours, just written, and wrong: never leave it
    return v;
  }
  return Status::Ok();
}

Status Archiver::WriteReport(const Input& in, const Target& target, const EncodeStats& st,
                             double encode_s, double verify_s, bool reused) const {
  const std::string& stem = target.stem;
  // Names: docs/json.md. A recovered report has no encode or verify time
  // (another instance's): null.
  cli::JsonObject j;
  j.Str("schema", "mcwd.report/1").Str("input", ValidUtf8(JoinPath(cfg_.in, in.parts[0])));
  j.Str("output", ValidUtf8(JoinPath(cfg_.out, stem + ".mcw")));
  j.Str("clip", ValidUtf8(target.clip),
        (in.kind == Input::kGltf || in.kind == Input::kAlembic) && !target.clip.empty());
  j.Str("archived_at", Now8601()).Int("source_bytes", static_cast<long long>(in.bytes));
  j.Int("bytes", static_cast<long long>(st.sizes.total))
      .Int("vertices", st.vertices)
      .Int("frames", st.frames);
  j.Num("bpvf", st.bpvf_total)
      .Num("bpvf_geometry", st.bpvf_geometry)
      .Num("kg_percent", st.kg_percent);
  j.Num("max_error", st.max_error)
      .Num("encode_seconds", encode_s, !reused)
      .Num("verify_seconds", verify_s, !reused);
  j.Str("target", TargetKindName(cfg_.encode.target));
  j.Num("target_value", cfg_.encode.target_value, cfg_.encode.target != TargetKind::kLossless);
  j.Bool("recovered", reused);
  // Never replaces a report (the name was free when the archive's was chosen).
  const int fd = ::open(cfg_.out.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return IoError(cfg_.out + ": " + ErrnoMessage(errno));
  Status s = WriteFileAt(fd, cfg_.out, stem + ".json", j.str() + "\n", /*replace=*/false);
  ::close(fd);
  if (s.code() == StatusCode::kInvalidArgument)
    return UnavailableError(s.message());  // made meanwhile
  return s;
}

void Archiver::Archive(const Input& in, const std::string& work, const std::vector<Target>& targets,
                       bool keep) {
  // Sources go to done/ under their own names; those of NAME.k.mcw (an
  // earlier input had NAME) into done/NAME.k/, so that no source is
  // replaced and the parts of one input stay together.
  Journal j;
  j.phase = "archive";
  j.primary = in.parts[0];
  j.parts = in.parts;
  j.targets = targets;
  j.del = cfg_.delete_source && !keep;
  j.dest = targets.empty() || targets[0].first_choice ? std::string() : targets[0].stem;
  Status s = WriteJournal(work, j);
  if (!s.ok()) log_.Event("error", {{"message", s.ToString()}});
  FinishArchive(work, j.dest, j.del);
}

void Archiver::FinishArchive(const std::string& work, const std::string& dest, bool del) {
  if (del) {
    for (const std::string& p : Entries(work)) RemoveTree(JoinPath(work, p));
    SyncDir(work);
    return;
  }
  const std::string done = JoinPath(cfg_.in, "done");
  auto fd = OpenOwnFolder(done, true);
  if (!fd.ok()) {
    log_.Event("error", {{"message", fd.status().ToString()}, {"kept", work}});
    return;
  }
  std::vector<std::string> errors;
  auto where = MoveParts(Entries(work), work, *fd, done, dest, &errors);
  if (!where.ok()) errors.push_back(where.status().ToString());
  for (const std::string& e : errors) log_.Event("error", {{"message", e}});
  ::close(*fd);
}

void Archiver::Quarantine(const Input& in, const std::string& work, const Status& why) {
  auto fd = OpenOwnFolder(cfg_.failed, true);
  if (!fd.ok()) {
    log_.Event("error", {{"message", fd.status().ToString()}, {"kept", work}});
    return;
  }
  // The first bad input of a NAME: its parts in failed/ and
  // NAME.reason.json; the k-th: failed/NAME.k/ and NAME.k.reason.json.
  // Nothing there is ever replaced.
  // (Names too long for a suffix are cut, with a hash: see Fit.)
  auto reason = [&](int k) { return Fit(Numbered(in.name, k), 12) + ".reason.json"; };
  int k = 1;
  for (;; ++k) {
    if (Exists(*fd, reason(k))) continue;
    bool free = true;
    if (k == 1) {
      for (const std::string& p : in.parts) free = free && !Exists(*fd, p);
    } else {
      free = !Exists(*fd, Fit(Numbered(in.name, k), 0));
    }
    if (free || k > 100000) break;
  }
  ::close(*fd);
  Journal j;
  j.phase = "quarantine";
  j.primary = in.parts[0];
  j.parts = in.parts;
  j.dest = k == 1 ? std::string() : Fit(Numbered(in.name, k), 0);
  j.reason = reason(k);
  cli::JsonObject r;
  r.Str("schema", "mcwd.reason/1").Str("input", ValidUtf8(JoinPath(cfg_.in, in.parts[0])));
  r.Str("code", StatusCodeName(why.code()));
  r.Int("exit_code", ExitCodeFor(why.code()))
      .Str("message", ValidUtf8(why.ToString()))
      .Str("failed_at", Now8601());
  r.Str("moved_to", ValidUtf8(j.dest.empty() ? cfg_.failed : JoinPath(cfg_.failed, j.dest)));
  j.text = r.str() + "\n";
  Status s = WriteJournal(work, j);
  if (!s.ok()) log_.Event("error", {{"message", s.ToString()}});
  FinishQuarantine(work, j.dest, j.reason, j.text);
}

void Archiver::FinishQuarantine(const std::string& work, const std::string& dest,
                                const std::string& reason, const std::string& text) {
  auto fd = OpenOwnFolder(cfg_.failed, true);
  if (!fd.ok()) {
    log_.Event("error", {{"message", fd.status().ToString()}, {"kept", work}});
    return;
  }
  std::vector<std::string> errors;
  auto where = MoveParts(Entries(work), work, *fd, cfg_.failed, dest, &errors);
  if (!where.ok()) errors.push_back(where.status().ToString());
  // The reason last; written already (a kill just after) when the same
  // text is there; another instance may have taken the name: the next.
  const std::string stem = reason.substr(0, reason.size() - 12);
  for (int k = 1; k < 100000; ++k) {
    const std::string name =
        k == 1 ? reason : Fit(stem + "." + std::to_string(k), 12) + ".reason.json";
    auto have = ReadRegularFile(JoinPath(cfg_.failed, name), 1 << 20);
    if (have.ok() && *have == text) break;
    Status s = WriteFileAt(*fd, cfg_.failed, name, text, /*replace=*/false);
    if (s.ok() || s.code() != StatusCode::kInvalidArgument) {
      if (!s.ok()) errors.push_back(s.ToString());
      break;
    }
  }
  for (const std::string& e : errors) log_.Event("error", {{"message", e}});
  ::close(*fd);
}

void Archiver::Return(const Input& in, const std::string& work) {
  Journal j;
  j.phase = "return";
  j.primary = in.parts[0];
  j.parts = in.parts;
  Status s = WriteJournal(work, j);
  if (!s.ok()) log_.Event("error", {{"message", s.ToString()}});
  FinishReturn(work);
}

void Archiver::FinishReturn(const std::string& work) {
  // Back where it came from, to be picked up again (by anyone).
  for (const std::string& p : Entries(work)) {
    const std::string from = JoinPath(work, p), to = JoinPath(cfg_.in, p);
    if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) != 0) {
      const int err = errno;
      // The copy of a buffer that another .gltf kept in IN: that one stays.
      if (err == EEXIST && SameBytes(from, to)) {
        ::unlink(from.c_str());
        continue;
      }
      log_.Event("error",
                 {{"message", "cannot return " + from + ": " + ErrnoMessage(err)}, {"kept", from}});
    }
  }
  SyncDir(cfg_.in);
}

namespace {

// The archives of an Alembic input, as PlanAlembic says: one per mesh when
// it has several (the mesh's object path as the target's clip: OpenSequence
// then reads that mesh), else one; each mesh skipped (no points or faces)
// goes to `skipped`. An archive that cannot be planned is the input's error.
Status AlembicTargets(const Input& in, const std::string& work, std::vector<Target>* targets,
                      std::vector<std::string>* skipped) {
  MCW_ASSIGN_OR_RETURN(AlembicPlan plan, PlanAlembic(JoinPath(work, in.parts[0]), false));
  for (const AlembicOutput& o : plan.outputs)
    targets->push_back({o.object, o.name.empty() ? in.name : in.name + "." + o.name, true});
  for (const AlembicMesh& m : plan.meshes)
    if (!m.skip.empty()) skipped->push_back(m.object + " (" + m.skip + ")");
  return Status::Ok();
}

}  // namespace

Archiver::Outcome Archiver::Handle(const Input& in, const std::string& work) {
  const double t0 = MonotonicSeconds();
  EncodeStats st;
  double verify_s = 0;
  const bool reused = false;
  // The folders the input will move to must be real folders (not links)
  // before anything is written: otherwise it waits in IN, retried.
  Status s = Status::Ok();
  for (const std::string& d :
       {cfg_.failed, cfg_.delete_source ? std::string() : JoinPath(cfg_.in, "done")}) {
    if (d.empty() || !s.ok()) continue;
    auto fd = OpenOwnFolder(d, false);
    if (fd.ok() && *fd >= 0) ::close(*fd);
    if (!fd.ok()) s = fd.status();
  }
  if (s.ok() && !in.rejected.empty()) s = BadInputError(in.rejected);
  // What to make: one archive, or one per clip of a glTF with several
  // (NAME.CLIP.mcw), or one per mesh of an Alembic archive with several
  // (NAME.MESH.mcw, as mcw encode names them; a static mesh as one frame).
  // Clips that cannot be asked for by name (unnamed but the first, or a name
  // used twice) and meshes without points or faces are not archived: the
  // source is then kept (in done/, even with --delete-source).
  std::vector<Target> targets;
  std::vector<std::string> skipped;
  if (s.ok() && in.kind == Input::kAlembic) {
    s = AlembicTargets(in, work, &targets, &skipped);
  } else if (s.ok()) {
    const std::vector<std::string> clips = in.kind == Input::kGltf
                                               ? ClipNames(JoinPath(work, in.parts[0]))
                                               : std::vector<std::string>{};
    if (clips.size() <= 1) {
      targets.push_back({clips.empty() ? std::string() : clips[0], in.name, true});
    } else {
      for (size_t i = 0; i < clips.size(); ++i) {
        const bool unique =
            std::find(clips.begin(), clips.begin() + long(i), clips[i]) == clips.begin() + long(i);
        if (!unique || (clips[i].empty() && i > 0)) {
          skipped.push_back("#" + std::to_string(i) + " '" + clips[i] + "'");
          continue;
        }
        targets.push_back({clips[i], in.name + "." + FileSafe(clips[i], i), true});
      }
    }
  }
  // Each archive's name: BASE, or BASE.2, BASE.3, ... where an earlier
  // input (another kind of file of that NAME, the NAME delivered again) has
  // it; reserved (OUT/.STEM.reserved) so that no other instance takes it.
  for (Target& t : targets) {
    if (!s.ok()) break;
    auto stem = Reserve(t.stem);
    if (!stem.ok()) s = stem.status();
    if (s.ok()) {
      t.first_choice = *stem == t.stem;
      t.stem = *stem;
    }
  }
  if (!s.ok() && s.code() == StatusCode::kBadInput && s.message().rfind("the name '", 0) == 0) {
    s = BadInputError(JoinPath(cfg_.in, in.parts[0]) + ": " + s.message());
  }
  if (s.ok()) {
    Journal j;
    j.phase = "encode";
    j.primary = in.parts[0];
    j.parts = in.parts;
    j.targets = targets;
    s = WriteJournal(work, j);
  }
  std::vector<std::string> written;
  EncodeStats total;
  double verify_total = 0;
  for (const Target& t : targets) {
    if (!s.ok()) break;
    const double t1 = MonotonicSeconds();
    verify_s = 0;
    s = EncodeAndVerify(in, work, t, &st, &verify_s);
    if (s.ok()) {
      written.push_back(JoinPath(cfg_.out, t.stem + ".mcw"));
      s = WriteReport(in, t, st, MonotonicSeconds() - t1 - verify_s, verify_s, reused);
      if (s.ok()) written.push_back(JoinPath(cfg_.out, t.stem + ".json"));
    }
    total.sizes.total += st.sizes.total;
    total.bpvf_total = st.bpvf_total;
    total.kg_percent = std::max(total.kg_percent, st.kg_percent);
    verify_total += verify_s;
  }
  if (!s.ok()) {
    // Ours, verified, but the input as a whole is not archived: it goes
    // back to IN (or to failed/), and what was made of it goes too (else
    // it would be made twice).
    for (const std::string& w : written) ::unlink(w.c_str());
    SyncDir(cfg_.out);
  }
  st = total;
  std::string out;
  for (const Target& t : targets)
    out += (out.empty() ? "" : ",") + JoinPath(cfg_.out, t.stem + ".mcw");
  if (s.ok()) {
    if (!skipped.empty()) {
      log_.Event("clips-not-archived", {{"input", JoinPath(cfg_.in, in.parts[0])},
                                        {"clips",
                                         [&] {
                                           std::string c;
                                           for (const std::string& k : skipped)
                                             c += (c.empty() ? "" : ", ") + k;
                                           return c;
                                         }()},
                                        {"source", "kept in done/"}});
    }
    Archive(in, work, targets, !skipped.empty());
    ::unlink(JoinPath(work, kJournal).c_str());
    ReleaseReservations(BaseName(work));
    retry_.erase(in.parts[0]);
    metrics_.Done(in.bytes, st.sizes.total, MonotonicSeconds() - t0);
    log_.Event("archived", {{"input", JoinPath(cfg_.in, in.parts[0])},
                            {"output", out},
                            {"bytes", st.sizes.total},
                            {"bpvf", st.bpvf_total},
                            {"kg_percent", st.kg_percent},
                            {"total_seconds", MonotonicSeconds() - t0},
                            {"recovered", LogValue::Bool(reused)}});
    return Outcome::kArchived;
  }
  ReleaseReservations(BaseName(work));
  // A name too long for a folder is the input's fault: no retry mends it.
  if (s.code() == StatusCode::kIoError &&
      s.message().find(ErrnoMessage(ENAMETOOLONG)) != std::string::npos) {
    s = BadInputError(s.message() + " (the input's name is too long)");
  }
  if (stop_.load() || !IsDataError(s.code())) {
    // Transient (disk full, I/O, stopped): back to IN, tried again later.
    Return(in, work);
    ::unlink(JoinPath(work, kJournal).c_str());
    if (!stop_.load()) {
      Backoff& b = retry_[in.parts[0]];
      b.attempts++;
      const double delay = std::min(300.0, std::pow(2.0, b.attempts - 1));
      b.next = MonotonicSeconds() + delay;
      metrics_.Retried();
      log_.Event("retry-later", {{"input", JoinPath(cfg_.in, in.parts[0])},
                                 {"retry_in_seconds", delay},
                                 {"message", s.ToString()}});
    } else {
      log_.Event("returned", {{"input", JoinPath(cfg_.in, in.parts[0])}, {"reason", "stopping"}});
    }
    return Outcome::kRetry;
  }
  // Messages name the input where the user put it, not our working folder.
  std::string msg = s.message();
  for (size_t at; (at = msg.find(work + "/")) != std::string::npos;)
    msg.replace(at, work.size(), cfg_.in);
  s = Status(s.code(), msg);
  Quarantine(in, work, s);
  ::unlink(JoinPath(work, kJournal).c_str());
  ReleaseReservations(BaseName(work));
  metrics_.Failed();
  log_.Event("failed", {{"input", JoinPath(cfg_.in, in.parts[0])},
                        {"moved_to", cfg_.failed},
                        {"code", StatusCodeName(s.code())},
                        {"message", s.ToString()}});
  return Outcome::kFailed;
}

bool Archiver::Process(const Input& in) {
  // Claim: the primary part first; whoever renames it owns the input.
  // A buffer that another .gltf in IN also names is not moved but copied
  // (hard-linked): it stays for that one, and the last user takes it.
  // The journal first: a kill between the renames leaves a folder whose
  // recovery returns every part.
  {
    Journal j;
    j.phase = "claim";
    j.primary = in.parts[0];
    j.parts = in.parts;
    Status s = WriteJournal(work_, j);
    if (!s.ok()) {
      log_.Event("error", {{"message", s.ToString()}});
      return false;
    }
  }
  auto drop_journal = [&] { ::unlink(JoinPath(work_, kJournal).c_str()); };
  std::vector<std::pair<std::string, bool>> claimed;  // name, copied
  for (size_t i = 0; i < in.parts.size(); ++i) {
    const std::string& p = in.parts[i];
    const std::string from = JoinPath(cfg_.in, p), to = JoinPath(work_, p);
    const bool copy = i > 0 && in.kind == Input::kGltf && SharedWithOthers(cfg_.in, in.parts[0], p);
    const bool ok =
        copy ? LinkOrCopy(from, to)
             : ::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0;
    if (!ok) {
      if (claimed.empty()) {  // taken by another process
        drop_journal();
        return false;
      }
      // A companion vanished under us: put back what we took.
      for (const auto& [c, copied] : claimed) {
        if (copied) {
          ::unlink(JoinPath(work_, c).c_str());
        } else {
          ::renameat2(AT_FDCWD, JoinPath(work_, c).c_str(), AT_FDCWD, JoinPath(cfg_.in, c).c_str(),
                      RENAME_NOREPLACE);
        }
      }
      drop_journal();
      LeaveIfNotEmpty();
      return false;
    }
    claimed.push_back({p, copy});
  }
  SyncDir(work_);
  log_.Event("claimed", {{"input", JoinPath(cfg_.in, in.parts[0])}, {"source_bytes", in.bytes}});
  // What was claimed is checked again where nobody else writes: a part
  // swapped for a link or a FIFO after the scan is quarantined, unopened.
  Input mine = in;
  for (size_t i = 0; i < mine.parts.size() && mine.rejected.empty(); ++i) {
    uint64_t bytes = 0;
    std::string sig;
    Stat(JoinPath(work_, mine.parts[i]), mine.kind == Input::kObjFolder && i == 1, &bytes, &sig,
         &mine.rejected);
  }
  Handle(mine, work_);
  LeaveIfNotEmpty();
  return true;
}

}  // namespace mcw::daemon
