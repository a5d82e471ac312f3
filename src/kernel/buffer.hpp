// buffer.hpp -- output buffers: malloc'ed, uninitialised, handed to numpy by bindings.cpp with
// a capsule that frees them (no copies).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <new>
#include <utility>

#include "arena.hpp"

namespace as3d {

// (Tried and dropped: transparent huge pages, madvise(MADV_HUGEPAGE), made the page faults
// take 4x more system time here; mmap(MAP_POPULATE) took the same.)  malloc, or, while the
// calling thread has recycled pages (the triangulation's, after it is destroyed: arena.hpp),
// whole pages from them, already faulted in.
inline void* big_alloc(std::size_t bytes) {
  if (RecycledPages* pages = current_pages())
    if (void* p = pages->take(bytes)) return p;
  void* p = std::malloc(bytes);
  if (!p) throw std::bad_alloc();
  return p;
}
inline void big_free(void* p) noexcept {
  if (p != nullptr && !release_mapped(p)) std::free(p);
}

template <class T>
class Buf {
 public:
  Buf() = default;
  // cols == 0: a 1-D array of `rows` entries.
  Buf(std::size_t rows, std::size_t cols) : rows_(rows), cols_(cols) {
    const std::size_t count = rows * std::max<std::size_t>(1, cols);
    p_ = static_cast<T*>(big_alloc(std::max<std::size_t>(1, count) * sizeof(T)));
  }
  Buf(const Buf&) = delete;
  Buf& operator=(const Buf&) = delete;
  Buf(Buf&& o) noexcept { swap(o); }
  Buf& operator=(Buf&& o) noexcept {
    swap(o);
    return *this;
  }
  ~Buf() { big_free(p_); }
  T* data() { return p_; }
  const T* data() const { return p_; }
  T& operator[](std::size_t i) { return p_[i]; }
  const T& operator[](std::size_t i) const { return p_[i]; }
  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }
  // Keep the first `rows` rows only (the tail goes back to the allocator).
  void truncate(std::size_t rows) {
    if (rows >= rows_) return;
    rows_ = rows;
    const std::size_t count = std::max<std::size_t>(1, rows * std::max<std::size_t>(1, cols_));
    if (shrink_mapped(p_, count * sizeof(T))) return;
    if (void* q = std::realloc(p_, count * sizeof(T))) p_ = static_cast<T*>(q);
  }
  // Give up ownership (the caller frees with big_free).
  T* release() noexcept {
    T* p = p_;
    p_ = nullptr;
    return p;
  }

 private:
  void swap(Buf& o) noexcept {
    std::swap(p_, o.p_);
    std::swap(rows_, o.rows_);
    std::swap(cols_, o.cols_);
  }
  T* p_ = nullptr;
  std::size_t rows_ = 0, cols_ = 0;
};

}  // namespace as3d
