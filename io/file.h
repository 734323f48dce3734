// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Files: positional reads and atomic, durable writes.
//
// Every output mcw makes goes through AtomicFile or AtomicDir: the data is
// written under a hidden temporary name in the destination folder, synced,
// then renamed into place (and the folder synced), so a reader of the folder
// sees either nothing or the whole file, and a crash leaves only a temporary
// (".NAME.tmp-...") behind. An existing output is replaced only when asked.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"

namespace mcw {

// A read-only file accessed by offset (pread), safe to share between threads.
class InputFile {
 public:
  InputFile() = default;
  ~InputFile();
  InputFile(InputFile&& o) noexcept;
  InputFile& operator=(InputFile&& o) noexcept;
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  static StatusOr<InputFile> Open(const std::string& path);
  const std::string& path() const { return path_; }
  uint64_t size() const { return size_; }
  // Reads exactly n bytes at offset; a short read is kTruncated.
  Status ReadAt(uint64_t offset, void* out, size_t n) const;

 private:
  std::string path_;
  int fd_ = -1;
  uint64_t size_ = 0;
};

// Memory for large frame buffers, straight from the kernel: mapped on
// demand (no zero-filling pass before use, nothing copied) and asked to be
// backed by transparent huge pages, so that filling it takes one page fault
// per 2 MiB instead of one per 4 KiB. Contents start as zeros.
class PageBuffer {
 public:
  PageBuffer() = default;
  ~PageBuffer();
  PageBuffer(PageBuffer&& o) noexcept;
  PageBuffer& operator=(PageBuffer&& o) noexcept;
  PageBuffer(const PageBuffer&) = delete;
  PageBuffer& operator=(const PageBuffer&) = delete;

  // Fails (kIo, "out of memory") when the mapping cannot be made.
  static StatusOr<PageBuffer> Allocate(size_t bytes);
  void* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  void* data_ = nullptr;
  size_t size_ = 0, mapped_ = 0;
};

// Reads a whole (small) file.
StatusOr<std::string> ReadFileToString(const std::string& path);

// True when path names an existing file or folder.
bool PathExists(const std::string& path);
bool IsDirectory(const std::string& path);

// The temporary name used for `final_path` while it is being written:
// ".BASENAME.tmp-PID-N" in the same folder (ignored by mcwd and by globbing).
std::string TemporaryPathFor(const std::string& final_path);

class AtomicFile {
 public:
  ~AtomicFile();  // removes the temporary unless committed
  AtomicFile(AtomicFile&& o) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;
  AtomicFile(const AtomicFile&) = delete;

  // Fails (kInvalidArgument) if final_path exists and !overwrite.
  static StatusOr<AtomicFile> Create(const std::string& final_path, bool overwrite);
  Status Write(const void* data, size_t n);
  // Discards everything written so far (the temporary becomes empty).
  Status Truncate();
  // Replaces n bytes at `offset` of what was written so far (a header whose
  // fields are known only at the end); offset + n must not pass the end.
  Status Overwrite(uint64_t offset, const void* data, size_t n);
  // Flushes, fsyncs, renames into place, fsyncs the folder.
  Status Commit();
  const std::string& final_path() const { return final_path_; }

 private:
  AtomicFile() = default;
  Status Flush();
  Status WriteOut(const char* p, size_t n);  // all of p[0, n) to the file, now
  std::string final_path_, temp_path_;
  int fd_ = -1;
  bool overwrite_ = false;
  bool committed_ = false;
  std::vector<char> buffer_;
};

// A folder built under a temporary name and renamed into place as a whole.
class AtomicDir {
 public:
  ~AtomicDir();  // removes the temporary folder unless committed
  AtomicDir(AtomicDir&& o) noexcept;
  AtomicDir& operator=(AtomicDir&&) = delete;
  AtomicDir(const AtomicDir&) = delete;

  static StatusOr<AtomicDir> Create(const std::string& final_path, bool overwrite);
  // Path of a file inside the temporary folder.
  std::string PathFor(const std::string& name) const { return temp_path_ + "/" + name; }
  // Writes one file inside the folder (synced).
  Status WriteFile(const std::string& name, const std::string& contents);
  Status Commit();

 private:
  AtomicDir() = default;
  std::string final_path_, temp_path_;
  bool overwrite_ = false;
  bool committed_ = false;
};

// Joins a folder and a name with one '/'.
std::string JoinPath(const std::string& dir, const std::string& name);
std::string BaseName(const std::string& path);
std::string DirName(const std::string& path);
// Lower-case extension with the dot (".pc2"), "" if none.
std::string Extension(const std::string& path);
std::string StripExtension(const std::string& path);
// The file STEM + EXT (EXT lower-case with its dot, e.g. ".obj") where the
// extension is matched without regard to case, so that Fox.PC2's mesh is
// found as Fox.obj, Fox.OBJ or Fox.Obj: the lower-case spelling when that
// exists, else the one regular file of STEM's folder whose name is STEM's
// base name and an extension differing only in case. "" when there is none,
// or more than one (ambiguous: the caller says no sibling was found).
std::string FindSibling(const std::string& stem, const std::string& ext);
// True when NAME is BASE followed by EXT, the extension's case aside (the
// rule FindSibling applies; mcwd's folder scan uses it on its own listing).
bool IsSiblingName(const std::string& name, const std::string& base, const std::string& ext);
std::string ErrnoMessage(int err);

}  // namespace mcw
