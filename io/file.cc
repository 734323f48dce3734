// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
#include "io/file.h"

#include <dirent.h>
#include <fcntl.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>

namespace mcw {

std::string ErrnoMessage(int err) { return std::strerror(err); }

std::string JoinPath(const std::string& dir, const std::string& name) {
  if (dir.empty()) return name;
  if (dir.back() == '/') return dir + name;
  return dir + "/" + name;
}

std::string BaseName(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  size_t slash = p.rfind('/');
  return slash == std::string::npos ? p : p.substr(slash + 1);
}

std::string DirName(const std::string& path) {
  std::string p = path;
  while (p.size() > 1 && p.back() == '/') p.pop_back();
  size_t slash = p.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return p.substr(0, slash);
}

std::string Extension(const std::string& path) {
  std::string base = BaseName(path);
  size_t dot = base.rfind('.');
  if (dot == std::string::npos || dot == 0) return "";
  std::string ext = base.substr(dot);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string StripExtension(const std::string& path) {
  std::string ext = Extension(path);
  if (ext.empty()) return path;
  return path.substr(0, path.size() - ext.size());
}

bool IsSiblingName(const std::string& name, const std::string& base, const std::string& ext) {
  return name.size() == base.size() + ext.size() && name.compare(0, base.size(), base) == 0 &&
         Extension(name) == ext;
}

std::string FindSibling(const std::string& stem, const std::string& ext) {
  const std::string exact = stem + ext;
  if (PathExists(exact)) return exact;
  const std::string dir = DirName(stem), base = BaseName(stem);
  DIR* d = ::opendir(dir.c_str());
  if (!d) return "";
  std::string found;
  int matches = 0;
  while (const dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (!IsSiblingName(name, base, ext)) continue;
    struct stat st;
    const std::string path = stem.find('/') == std::string::npos ? name : JoinPath(dir, name);
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    found = path;
    ++matches;
  }
  ::closedir(d);
  return matches == 1 ? found : "";
}

bool PathExists(const std::string& path) {
  struct stat st;
  return ::lstat(path.c_str(), &st) == 0;
}

bool IsDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// ---------------------------------------------------------------- InputFile

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}
InputFile::InputFile(InputFile&& o) noexcept
    : path_(std::move(o.path_)), fd_(o.fd_), size_(o.size_) {
  o.fd_ = -1;
}
InputFile& InputFile::operator=(InputFile&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(o.path_);
    fd_ = o.fd_;
    size_ = o.size_;
    o.fd_ = -1;
  }
  return *this;
}

StatusOr<InputFile> InputFile::Open(const std::string& path) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    int err = errno;
    Status s = (err == ENOENT || err == ENOTDIR || err == EISDIR)
                   ? BadInputError(path + ": cannot open: " + ErrnoMessage(err))
                   : IoError(path + ": cannot open: " + ErrnoMessage(err));
    return s;
  }
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    int err = errno;
    ::close(fd);
    return IoError(path + ": cannot stat: " + ErrnoMessage(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    return BadInputError(path + ": is a folder, expected a file");
  }
  InputFile f;
  f.path_ = path;
  f.fd_ = fd;
  f.size_ = static_cast<uint64_t>(st.st_size);
  return f;
}

Status InputFile::ReadAt(uint64_t offset, void* out, size_t n) const {
  if (offset > size_ || n > size_ - offset) {
    return TruncatedError(path_ + ": file ends at byte " + std::to_string(size_) + ", needed " +
                          std::to_string(n) + " bytes at offset " + std::to_string(offset));
  }
  char* p = static_cast<char*>(out);
  while (n > 0) {
    ssize_t r = ::pread(fd_, p, n, static_cast<off_t>(offset));
    if (r < 0) {
      if (errno == EINTR) continue;
      return IoError(path_ + ": read failed: " + ErrnoMessage(errno));
    }
    if (r == 0) return TruncatedError(path_ + ": file shrank while reading");
    p += r;
    n -= static_cast<size_t>(r);
    offset += static_cast<uint64_t>(r);
  }
  return Status::Ok();
}

StatusOr<std::string> ReadFileToString(const std::string& path) {
  MCW_ASSIGN_OR_RETURN(InputFile f, InputFile::Open(path));
  std::string s(f.size(), '\0');
  MCW_RETURN_IF_ERROR(f.ReadAt(0, s.data(), s.size()));
  return s;
}

// ---------------------------------------------------------------- PageBuffer

PageBuffer::~PageBuffer() {
  if (data_) ::munmap(data_, mapped_);
}
PageBuffer::PageBuffer(PageBuffer&& o) noexcept
    : data_(o.data_), size_(o.size_), mapped_(o.mapped_) {
  o.data_ = nullptr;
  o.size_ = o.mapped_ = 0;
}
PageBuffer& PageBuffer::operator=(PageBuffer&& o) noexcept {
  if (this != &o) {
    if (data_) ::munmap(data_, mapped_);
    data_ = o.data_;
    size_ = o.size_;
    mapped_ = o.mapped_;
    o.data_ = nullptr;
    o.size_ = o.mapped_ = 0;
  }
  return *this;
}

StatusOr<PageBuffer> PageBuffer::Allocate(size_t bytes) {
  PageBuffer b;
  b.size_ = bytes;
  b.mapped_ = std::max<size_t>(bytes, 1);
  void* p = ::mmap(nullptr, b.mapped_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED)
    return IoError("out of memory (a buffer of " + std::to_string(bytes) + " bytes)");
  b.data_ = p;
#ifdef MADV_HUGEPAGE
  // Advice only: where huge pages are off or scarce, small pages serve.
  ::madvise(p, b.mapped_, MADV_HUGEPAGE);
#endif
  return b;
}

// ---------------------------------------------------------------- temporaries

std::string TemporaryPathFor(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  // Built by appending: GCC 12 warns falsely (-Wrestrict, PR 105329) on "." + string.
  std::string name(1, '.');
  name += BaseName(final_path);
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += '-';
  name += std::to_string(counter.fetch_add(1));
  return JoinPath(DirName(final_path), name);
}

static Status SyncDir(const std::string& dir) {
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return IoError(dir + ": cannot open folder to sync: " + ErrnoMessage(errno));
  int r = ::fsync(fd);
  int err = errno;
  ::close(fd);
  // Some file systems (e.g. certain FUSE mounts) refuse fsync on folders.
  if (r != 0 && err != EINVAL && err != ENOTSUP)
    return IoError(dir + ": fsync failed: " + ErrnoMessage(err));
  return Status::Ok();
}

// rename() that refuses to replace an existing target unless overwrite.
static Status RenameInto(const std::string& from, const std::string& to, bool overwrite) {
  if (overwrite) {
    if (::rename(from.c_str(), to.c_str()) != 0)
      return IoError(to + ": rename failed: " + ErrnoMessage(errno));
    return Status::Ok();
  }
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0)
    return Status::Ok();
  int err = errno;
  if (err == EEXIST) return InvalidArgumentError(to + ": exists (pass --force to overwrite)");
  if (err == EINVAL || err == ENOSYS) {
    // File system without RENAME_NOREPLACE: link() also refuses to replace.
    if (::link(from.c_str(), to.c_str()) == 0) {
      ::unlink(from.c_str());
      return Status::Ok();
    }
    err = errno;
    if (err == EEXIST) return InvalidArgumentError(to + ": exists (pass --force to overwrite)");
  }
  return IoError(to + ": rename failed: " + ErrnoMessage(err));
}

// ---------------------------------------------------------------- AtomicFile

AtomicFile::AtomicFile(AtomicFile&& o) noexcept
    : final_path_(std::move(o.final_path_)),
      temp_path_(std::move(o.temp_path_)),
      fd_(o.fd_),
      overwrite_(o.overwrite_),
      committed_(o.committed_),
      buffer_(std::move(o.buffer_)) {
  o.fd_ = -1;
  o.committed_ = true;
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

StatusOr<AtomicFile> AtomicFile::Create(const std::string& final_path, bool overwrite) {
  if (!overwrite && PathExists(final_path)) {
    return InvalidArgumentError(final_path + ": exists (pass --force to overwrite)");
  }
  if (IsDirectory(final_path))
    return InvalidArgumentError(final_path + ": is a folder, expected a file name");
  AtomicFile f;
  f.final_path_ = final_path;
  f.temp_path_ = TemporaryPathFor(final_path);
  f.overwrite_ = overwrite;
  f.fd_ = ::open(f.temp_path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (f.fd_ < 0) {
    int err = errno;
    f.committed_ = true;  // nothing to remove
    return IoError(final_path + ": cannot create: " + ErrnoMessage(err));
  }
  f.buffer_.reserve(1 << 20);
  return f;
}

Status AtomicFile::Flush() {
  MCW_RETURN_IF_ERROR(WriteOut(buffer_.data(), buffer_.size()));
  buffer_.clear();
  return Status::Ok();
}

Status AtomicFile::WriteOut(const char* p, size_t n) {
  while (n > 0) {
    ssize_t r = ::write(fd_, p, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      // Out of space (or over a file-size limit): temporary, a retry may succeed.
      return (err == ENOSPC || err == EDQUOT || err == EFBIG)
                 ? UnavailableError(final_path_ + ": write failed: " + ErrnoMessage(err))
                 : IoError(final_path_ + ": write failed: " + ErrnoMessage(err));
    }
    p += r;
    n -= static_cast<size_t>(r);
  }
  return Status::Ok();
}

Status AtomicFile::Write(const void* data, size_t n) {
  if (fd_ < 0) return InternalError(final_path_ + ": write after commit");
  const char* p = static_cast<const char*>(data);
  if (buffer_.size() + n > buffer_.capacity()) {
    MCW_RETURN_IF_ERROR(Flush());
    // As large as the buffer: written from the caller's memory (no copy).
    if (n >= buffer_.capacity()) return WriteOut(p, n);
  }
  buffer_.insert(buffer_.end(), p, p + n);
  return Status::Ok();
}

Status AtomicFile::Truncate() {
  if (fd_ < 0) return InternalError(final_path_ + ": truncate after commit");
  buffer_.clear();
  if (::ftruncate(fd_, 0) != 0 || ::lseek(fd_, 0, SEEK_SET) != 0) {
    return IoError(final_path_ + ": cannot truncate: " + ErrnoMessage(errno));
  }
  return Status::Ok();
}

Status AtomicFile::Overwrite(uint64_t offset, const void* data, size_t n) {
  if (fd_ < 0) return InternalError(final_path_ + ": overwrite after commit");
  MCW_RETURN_IF_ERROR(Flush());
  struct stat st;
  if (::fstat(fd_, &st) != 0 || offset > uint64_t(st.st_size) || n > uint64_t(st.st_size) - offset)
    return InternalError(final_path_ + ": overwrite past the end of what was written");
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t r = ::pwrite(fd_, p, n, static_cast<off_t>(offset));
    if (r < 0) {
      if (errno == EINTR) continue;
      return IoError(final_path_ + ": write failed: " + ErrnoMessage(errno));
    }
    p += r;
    n -= static_cast<size_t>(r);
    offset += static_cast<uint64_t>(r);
  }
  return Status::Ok();
}

Status AtomicFile::Commit() {
  if (fd_ < 0) return InternalError(final_path_ + ": committed twice");
  MCW_RETURN_IF_ERROR(Flush());
  if (::fsync(fd_) != 0) {
    int err = errno;
    return (err == ENOSPC || err == EDQUOT || err == EFBIG)
               ? UnavailableError(final_path_ + ": fsync failed: " + ErrnoMessage(err))
               : IoError(final_path_ + ": fsync failed: " + ErrnoMessage(err));
  }
  if (::close(fd_) != 0) {
    fd_ = -1;
    return IoError(final_path_ + ": close failed: " + ErrnoMessage(errno));
  }
  fd_ = -1;
  MCW_RETURN_IF_ERROR(RenameInto(temp_path_, final_path_, overwrite_));
  committed_ = true;
  return SyncDir(DirName(final_path_));
}

// ---------------------------------------------------------------- AtomicDir

static void RemoveTree(const std::string& path) {
  DIR* d = ::opendir(path.c_str());
  if (d) {
    while (dirent* e = ::readdir(d)) {
      std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      std::string child = JoinPath(path, name);
      if (IsDirectory(child))
        RemoveTree(child);
      else
        ::unlink(child.c_str());
    }
    ::closedir(d);
  }
  ::rmdir(path.c_str());
}

AtomicDir::AtomicDir(AtomicDir&& o) noexcept
    : final_path_(std::move(o.final_path_)),
      temp_path_(std::move(o.temp_path_)),
      overwrite_(o.overwrite_),
      committed_(o.committed_) {
  o.committed_ = true;
}

AtomicDir::~AtomicDir() {
  if (!committed_ && !temp_path_.empty()) RemoveTree(temp_path_);
}

StatusOr<AtomicDir> AtomicDir::Create(const std::string& final_path_in, bool overwrite) {
  std::string final_path = final_path_in;
  while (final_path.size() > 1 && final_path.back() == '/') final_path.pop_back();
  if (!overwrite && PathExists(final_path)) {
    return InvalidArgumentError(final_path + ": exists (pass --force to overwrite)");
  }
  AtomicDir d;
  d.final_path_ = final_path;
  d.temp_path_ = TemporaryPathFor(final_path);
  d.overwrite_ = overwrite;
  if (::mkdir(d.temp_path_.c_str(), 0755) != 0) {
    int err = errno;
    d.committed_ = true;
    return IoError(final_path + ": cannot create folder: " + ErrnoMessage(err));
  }
  return d;
}

Status AtomicDir::WriteFile(const std::string& name, const std::string& contents) {
  std::string p = PathFor(name);
  int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0)
    return IoError(JoinPath(final_path_, name) + ": cannot create: " + ErrnoMessage(errno));
  const char* c = contents.data();
  size_t n = contents.size();
  while (n > 0) {
    ssize_t r = ::write(fd, c, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      ::close(fd);
      return (err == ENOSPC || err == EDQUOT || err == EFBIG)
                 ? UnavailableError(JoinPath(final_path_, name) +
                                    ": write failed: " + ErrnoMessage(err))
                 : IoError(JoinPath(final_path_, name) + ": write failed: " + ErrnoMessage(err));
    }
    c += r;
    n -= static_cast<size_t>(r);
  }
  if (::fsync(fd) != 0) {
    int err = errno;
    ::close(fd);
    return IoError(JoinPath(final_path_, name) + ": fsync failed: " + ErrnoMessage(err));
  }
  ::close(fd);
  return Status::Ok();
}

Status AtomicDir::Commit() {
  MCW_RETURN_IF_ERROR(SyncDir(temp_path_));
  if (overwrite_ && PathExists(final_path_)) {
    // A folder cannot be renamed over a non-empty one: move the old one aside
    // first, then put the new one in place, then drop the old one.
    std::string aside = TemporaryPathFor(final_path_);
    if (::rename(final_path_.c_str(), aside.c_str()) != 0) {
      return IoError(final_path_ + ": cannot move the old output aside: " + ErrnoMessage(errno));
    }
    if (::rename(temp_path_.c_str(), final_path_.c_str()) != 0) {
      int err = errno;
      ::rename(aside.c_str(), final_path_.c_str());
      return IoError(final_path_ + ": rename failed: " + ErrnoMessage(err));
    }
    committed_ = true;
    if (IsDirectory(aside))
      RemoveTree(aside);
    else
      ::unlink(aside.c_str());
  } else {
    MCW_RETURN_IF_ERROR(RenameInto(temp_path_, final_path_, false));
    committed_ = true;
  }
  return SyncDir(DirName(final_path_));
}

}  // namespace mcw
