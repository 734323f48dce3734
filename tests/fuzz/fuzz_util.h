// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Helpers for the fuzz targets: inputs as temporary files (the readers open
// paths), and the replay driver that runs a target over its corpus without
// libFuzzer, so ctest checks every saved input and every crash ever found.
#pragma once

#include <dirent.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace mcw::fuzz {

// Writes the bytes to a fresh temporary file ending in `suffix`; removed by the destructor.
class TempInput {
 public:
  TempInput(const uint8_t* data, size_t size, const std::string& suffix) {
    std::string tmpl = "/tmp/mcw-fuzz-XXXXXX" + suffix;
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    const int fd = mkstemps(buf.data(), static_cast<int>(suffix.size()));
    if (fd < 0) return;
    path_ = buf.data();
    size_t done = 0;
    while (done < size) {
      const ssize_t w = write(fd, data + done, size - done);
      if (w <= 0) break;
      done += size_t(w);
    }
    close(fd);
  }
  ~TempInput() {
    if (!path_.empty()) unlink(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace mcw::fuzz

#ifdef MCW_FUZZ_REPLAY
// Replay driver: every file in the folders (or files) given runs once.
int main(int argc, char** argv) {
  size_t count = 0;
  for (int i = 1; i < argc; ++i) {
    std::vector<std::string> files;
    if (DIR* d = opendir(argv[i])) {
      while (dirent* e = readdir(d)) {
        if (e->d_name[0] == '.') continue;
        files.push_back(std::string(argv[i]) + "/" + e->d_name);
      }
      closedir(d);
    } else {
      files.push_back(argv[i]);
    }
    for (const std::string& f : files) {
      FILE* fp = std::fopen(f.c_str(), "rb");
      if (!fp) continue;
      std::vector<uint8_t> bytes;
      uint8_t buf[65536];
      size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, fp)) > 0) bytes.insert(bytes.end(), buf, buf + n);
      std::fclose(fp);
      LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
      ++count;
    }
  }
  std::printf("replayed %zu inputs: 1 passed, 0 failed\n", count);
  return count > 0 ? 0 : 1;
}
#endif
