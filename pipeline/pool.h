// SPDX-FileCopyrightText: 2026 The mcw authors
// SPDX-License-Identifier: Apache-2.0
// Objects kept for reuse between GOFs (GOF-sized buffers, parsed chunks).
//
// Allocating a GOF buffer per GOF costs its page faults every time (7.7 MB
// for a 64-frame GOF of samba: about a tenth of the encoder's time went to
// faulting in fresh pages). A thread_local buffer is not the fix: a TBB
// thread that waits inside a nested parallel loop (a GOF's subbands) may take
// another GOF's task and re-enter the same code while its first call still
// uses the buffer. A pool hands each caller its own object; it holds at most
// as many as were ever in use at once, and frees them with its owner (one
// file being encoded or read).
#pragma once

#include <mutex>
#include <utility>
#include <vector>

#include "kernels/kernels.h"

namespace mcw {

template <class T>
class Pool {
 public:
  // An object left by an earlier Put (contents as left), or a new one.
  T Get() {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.empty()) return T();
    T t = std::move(free_.back());
    free_.pop_back();
    return t;
  }
  void Put(T t) {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(std::move(t));
  }

 private:
  std::mutex mu_;
  std::vector<T> free_;
};

using Buffer = kernels::AlignedVector<int32_t>;
using BufferPool = Pool<Buffer>;

// A buffer of `size` values, from `pool` when there is one. Contents are
// unspecified (a reused buffer keeps what it held; a new one is not zeroed).
inline Buffer GetBuffer(BufferPool* pool, size_t size) {
  Buffer b = pool ? pool->Get() : Buffer();
  b.clear();  // a buffer too small is then reallocated without copying
  b.resize(size);
  return b;
}
inline void PutBuffer(BufferPool* pool, Buffer&& b) {
  if (pool && b.capacity() > 0) pool->Put(std::move(b));
}

// A buffer from the pool for one scope, handed back when it ends.
class ScopedBuffer {
 public:
  ScopedBuffer(BufferPool* pool, size_t size) : pool_(pool), buf_(GetBuffer(pool, size)) {}
  ~ScopedBuffer() { PutBuffer(pool_, std::move(buf_)); }
  ScopedBuffer(const ScopedBuffer&) = delete;
  ScopedBuffer& operator=(const ScopedBuffer&) = delete;
  int32_t* data() { return buf_.data(); }
  const int32_t* data() const { return buf_.data(); }
  size_t size() const { return buf_.size(); }
  int32_t& operator[](size_t i) { return buf_[i]; }
  const int32_t& operator[](size_t i) const { return buf_[i]; }
  Buffer& get() { return buf_; }

 private:
  BufferPool* pool_;
  Buffer buf_;
};

}  // namespace mcw
