// arena.hpp -- memory for the triangulation's containers, faulted in ahead of the insertion.
//
// CGAL's Compact_container (the cells and vertices of a triangulation) takes its blocks from
// CGAL_ALLOCATOR(T) and threads its free list through every new block at once, so each block's
// pages are first touched, one page fault and one zeroed page at a time, by the inserting
// thread: about 10% of a sequential insertion at 1e6 points (measured: the same insertion on
// memory already faulted in took 4.6-4.7 s instead of 5.1 s; docs/performance_kernel.md).
// The sequential insertion uses one core; while it runs, a helper thread faults in the pages
// of one reserved range a little ahead of it, and the insertion's large blocks are cut from
// the front of that range.
//
// The arena is active only in the thread that set it (`ArenaScope`), for allocations of at
// least kArenaMinBytes (the containers' blocks; CGAL's small allocations, e.g. the GMP
// numbers of the exact predicates, go to std::allocator as before), and only where the
// helper is ahead (else std::allocator: the insertion never waits for it).  Blocks are never
// given back one at a time: the arena's memory goes when the arena dies, after the
// triangulation (declare the arena first), or to RecycledPages.  Where mmap is missing the
// arena hands out nothing and CGAL_ALLOCATOR is std::allocator in effect.
//
// After the insertion the same pages, already faulted in, are given to the table passes'
// large buffers (`RecycledPages`, taken by buffer.hpp's big_alloc in the thread that set them):
// the triangulation is destroyed before the triangle and edge tables are allocated, so its
// memory would otherwise be unmapped and fresh pages faulted in again for the tables.  Such a
// buffer is a range of whole pages; it is recorded in `mapped_ranges()`, and big_free unmaps
// it, from any thread (numpy frees the tables whenever it drops them).
//
// Kept pages (`keep_pages`, off by default): a process that computes one spectrum after
// another (a worker of alphashape3d_plugins.tiled, one tile after the other) can keep that
// range, faulted in, from one call to the next, instead of unmapping it and faulting in and
// zeroing fresh pages every time (about 13% of a sequential call's time, all of it in the
// OS).  The next call's insertion and tables then reuse it; the range is lent to one call at a
// time, and is free again once that call's table buffers are all freed.
//
// This header must come before any CGAL header (it defines CGAL_ALLOCATOR).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#ifdef CGAL_ALLOCATOR
#error "arena.hpp must be included before any CGAL header"
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/mman.h>
#include <unistd.h>
#define AS3D_HAVE_MMAP 1
#else
#define AS3D_HAVE_MMAP 0
#endif

namespace as3d {

constexpr std::size_t kArenaMinBytes = std::size_t(64) << 10;  // smaller: std::allocator
constexpr std::size_t kArenaStep = std::size_t(2) << 20;       // the helper's steps

inline std::size_t page_size() {
#if AS3D_HAVE_MMAP
  static const std::size_t page = std::size_t(sysconf(_SC_PAGESIZE));
  return page;
#else
  return 4096;
#endif
}

inline std::size_t round_to_pages(std::size_t bytes) {
  const std::size_t page = page_size();
  return (bytes + page - 1) / page * page;
}

// `bytes` (whole pages) of address space, nothing committed until touched (MAP_NORESERVE);
// nullptr when mmap fails or is missing.
inline char* reserve_pages(std::size_t bytes) {
#if AS3D_HAVE_MMAP
  void* m = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                 MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  return m == MAP_FAILED ? nullptr : static_cast<char*>(m);
#else
  (void)bytes;
  return nullptr;
#endif
}

// The kept range (keep_pages): at most one, lent to one call at a time.
struct KeptRange {
  std::mutex mutex;
  bool enabled = false;
  char* base = nullptr;          // the range (null: none)
  std::size_t bytes = 0;
  bool lent = false;             // a call's arena or recycled pages hold it
  std::int64_t alive = 0;        // its pieces still alive as table buffers
};
inline KeptRange& kept_range() {
  static KeptRange kept;
  return kept;
}

// (Lock held.) Unmap the kept range if nothing holds it and keeping is off.
inline void drop_kept_if_unused(KeptRange& k) {
#if AS3D_HAVE_MMAP
  if (k.base != nullptr && !k.enabled && !k.lent && k.alive == 0) {
    munmap(k.base, k.bytes);
    k.base = nullptr;
    k.bytes = 0;
  }
#else
  (void)k;
#endif
}

// The kept range for a call that needs `bytes` (reserved: MAP_NORESERVE), or (nullptr, 0)
// when keeping is off or the range is held (another call, or its table buffers are alive).
// A free range smaller than `bytes` is replaced by a new one of `bytes`.
inline std::pair<char*, std::size_t> borrow_kept(std::size_t bytes) {
#if AS3D_HAVE_MMAP
  KeptRange& k = kept_range();
  std::lock_guard<std::mutex> lock(k.mutex);
  if (!k.enabled || k.lent || k.alive > 0) return {nullptr, 0};
  bytes = round_to_pages(bytes);
  if (k.base != nullptr && k.bytes < bytes) {
    munmap(k.base, k.bytes);
    k.base = nullptr;
    k.bytes = 0;
  }
  if (k.base == nullptr) {
    k.base = reserve_pages(bytes);
    if (k.base == nullptr) return {nullptr, 0};
    k.bytes = bytes;
  }
  k.lent = true;
  return {k.base, k.bytes};
#else
  (void)bytes;
  return {nullptr, 0};
#endif
}

// The call is done with the kept range; `pieces` of it live on as table buffers.
inline void return_kept(std::int64_t pieces) noexcept {
  KeptRange& k = kept_range();
  std::lock_guard<std::mutex> lock(k.mutex);
  k.lent = false;
  k.alive += pieces;
  drop_kept_if_unused(k);
}

// Whether keeping is on; turning it off unmaps the kept range once nothing holds it.
inline bool keep_pages_on() {
  KeptRange& k = kept_range();
  std::lock_guard<std::mutex> lock(k.mutex);
  return k.enabled;
}

inline bool set_keep_pages(bool on) {
  KeptRange& k = kept_range();
  std::lock_guard<std::mutex> lock(k.mutex);
  const bool was = k.enabled;
  k.enabled = on;
  drop_kept_if_unused(k);
  return was;
}

class PrefaultArena {
 public:
  // `max_bytes` of address space are reserved (MAP_NORESERVE: nothing is committed until the
  // helper touches it); blocks are cut from the front, in order; the helper keeps `ahead`
  // bytes faulted in beyond the front (more would only raise the peak of small inputs).
  PrefaultArena(std::size_t max_bytes, std::size_t ahead) : ahead_(ahead) {
    if (std::pair<char*, std::size_t> kept = borrow_kept(max_bytes); kept.first != nullptr) {
      base_ = kept.first;  // kept pages (already faulted in, up to the last call's use)
      mapped_ = kept.second;
      kept_ = true;
    } else {
      mapped_ = round_to_pages(max_bytes);
      base_ = reserve_pages(mapped_);
      if (base_ == nullptr) {  // no arena: std::allocator
        mapped_ = 0;
        return;
      }
    }
    helper_ = std::thread([this]() { prefault(); });
  }
  PrefaultArena(const PrefaultArena&) = delete;
  PrefaultArena& operator=(const PrefaultArena&) = delete;
  ~PrefaultArena() {
    stop();
#if AS3D_HAVE_MMAP
    if (base_ != nullptr && !kept_) munmap(base_, mapped_);
#endif
    if (base_ != nullptr && kept_) return_kept(0);
  }

  // The helper stops (the insertion is over) and the reservation beyond the used front is
  // unmapped (the pages faulted in ahead and never used, and the untouched rest), unless it
  // is the kept range (all of it goes on to the table buffers).
  void stop() {
    stop_.store(true, std::memory_order_release);
    if (helper_.joinable()) helper_.join();
#if AS3D_HAVE_MMAP
    const std::size_t keep = round_to_pages(offset_);
    if (base_ != nullptr && !kept_ && keep < mapped_) {
      munmap(base_ + keep, mapped_ - keep);
      mapped_ = keep;
      ready_.store(std::min(ready_.load(std::memory_order_acquire), keep),
                   std::memory_order_release);
    }
#endif
  }

  // `bytes` from the part already faulted in (64-byte aligned), or nullptr: the caller then
  // uses std::allocator (the insertion never waits for the helper).
  void* allocate(std::size_t bytes) {
    bytes = (bytes + 63) & ~std::size_t(63);
    if (base_ == nullptr || offset_ + bytes > ready_.load(std::memory_order_acquire))
      return nullptr;
    void* p = base_ + offset_;
    offset_ += bytes;
    offset_out_.store(offset_, std::memory_order_release);
    return p;
  }

  // Whether p was cut from this arena (then it is not freed on its own).
  bool owns(const void* p) const {
    const auto* c = static_cast<const char*>(p);
    return base_ != nullptr && c >= base_ && c < base_ + offset_;
  }

  std::size_t bytes_used() const { return offset_; }
  bool kept() const { return kept_; }

  // The used front, whole pages (all of the kept range), for RecycledPages once nothing cut
  // from it is alive (the triangulation is destroyed); the arena forgets it.
  std::pair<char*, std::size_t> take_used() {
    stop();
    std::pair<char*, std::size_t> out(base_, base_ != nullptr ? mapped_ : 0);
    base_ = nullptr;
    mapped_ = 0;
    offset_ = 0;
    return out;
  }

 private:
  // The helper: keeps `ahead_` bytes faulted in beyond the front in use, one byte written
  // per page, always beyond what has been published (so never where the insertion writes).
  void prefault() {
#if AS3D_HAVE_MMAP
    const std::size_t page = page_size();
    std::size_t ready = 0;
    while (!stop_.load(std::memory_order_acquire) && ready < mapped_) {
      if (ready >= offset_out_.load(std::memory_order_acquire) + ahead_) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      const std::size_t end = std::min(mapped_, ready + kArenaStep);
      volatile char* c = base_;
      for (std::size_t off = ready; off < end; off += page) c[off] = 0;
      ready = end;
      ready_.store(ready, std::memory_order_release);
    }
#endif
  }

  char* base_ = nullptr;
  std::size_t ahead_;
  std::size_t mapped_ = 0;                 // bytes mapped from base_
  std::atomic<std::size_t> ready_{0};      // bytes faulted in from base_ (helper)
  std::atomic<std::size_t> offset_out_{0}; // offset_, for the helper
  std::atomic<bool> stop_{false};
  std::size_t offset_ = 0;                 // bytes handed out (the owning thread only)
  bool kept_ = false;                      // base_ is the kept range (never unmapped here)
  std::thread helper_;
};

// Ranges of whole pages handed out by RecycledPages and not yet freed: start -> (bytes,
// whether it is a piece of the kept range, never unmapped on its own).
struct MappedRanges {
  std::mutex mutex;
  std::unordered_map<const void*, std::pair<std::size_t, bool>> bytes;
};
inline MappedRanges& mapped_ranges() {
  static MappedRanges ranges;
  return ranges;
}

// If p was handed out by RecycledPages: unmap it (a piece of the kept range: count it freed)
// and return true.
inline bool release_mapped(void* p) noexcept {
#if AS3D_HAVE_MMAP
  MappedRanges& r = mapped_ranges();
  std::pair<std::size_t, bool> range;
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    if (r.bytes.empty()) return false;
    auto it = r.bytes.find(p);
    if (it == r.bytes.end()) return false;
    range = it->second;
    r.bytes.erase(it);
  }
  if (!range.second) {
    munmap(p, range.first);
    return true;
  }
  KeptRange& k = kept_range();
  std::lock_guard<std::mutex> lock(k.mutex);
  --k.alive;
  drop_kept_if_unused(k);
  return true;
#else
  (void)p;
  return false;
#endif
}

// If p was handed out by RecycledPages: keep its first `bytes` (whole pages), unmap the rest
// (not in the kept range: its tail stays with the piece), and return true.
inline bool shrink_mapped(void* p, std::size_t bytes) noexcept {
#if AS3D_HAVE_MMAP
  const std::size_t keep = std::max<std::size_t>(page_size(), round_to_pages(bytes));
  MappedRanges& r = mapped_ranges();
  std::lock_guard<std::mutex> lock(r.mutex);
  if (r.bytes.empty()) return false;
  auto it = r.bytes.find(p);
  if (it == r.bytes.end()) return false;
  if (keep < it->second.first && !it->second.second) {
    munmap(static_cast<char*>(p) + keep, it->second.first - keep);
    it->second.first = keep;
  }
  return true;
#else
  (void)p;
  (void)bytes;
  return false;
#endif
}

// Pages already faulted in (the triangulation's, once it is destroyed), cut from the front
// into ranges of whole pages for large buffers; what is not handed out is unmapped at the end
// (the kept range: given back whole, see return_kept).
class RecycledPages {
 public:
  static constexpr std::size_t kMinBytes = std::size_t(1) << 20;  // smaller: malloc

  RecycledPages() = default;
  // [range.first, range.first + range.second): whole pages, faulted in, owned from now on
  // (`kept`: the kept range, lent to this call).
  RecycledPages(std::pair<char*, std::size_t> range, bool kept)
      : next_(range.first), end_(range.first != nullptr ? range.first + range.second : nullptr),
        kept_(kept && range.first != nullptr) {}
  RecycledPages(const RecycledPages&) = delete;
  RecycledPages& operator=(const RecycledPages&) = delete;
  ~RecycledPages() {
    if (kept_) {
      return_kept(pieces_);
      return;
    }
#if AS3D_HAVE_MMAP
    if (end_ > next_) munmap(next_, std::size_t(end_ - next_));
#endif
  }

  // `bytes` rounded up to whole pages from the front of what is left, or nullptr.
  void* take(std::size_t bytes) {
    if (bytes < kMinBytes) return nullptr;
    const std::size_t need = round_to_pages(bytes);
    if (std::size_t(end_ - next_) < need) return nullptr;
    char* p = next_;
    MappedRanges& r = mapped_ranges();
    std::lock_guard<std::mutex> lock(r.mutex);
    r.bytes.emplace(p, std::make_pair(need, kept_));
    next_ += need;
    pieces_ += kept_ ? 1 : 0;
    return p;
  }

 private:
  char* next_ = nullptr;  // [next_, end_): not handed out
  char* end_ = nullptr;
  bool kept_ = false;
  std::int64_t pieces_ = 0;  // pieces of the kept range handed out
};

// The calling thread's current arena or recycled pages (null: none), and the scope that sets
// it for its lifetime.
template <class T>
inline T*& thread_current() {
  static thread_local T* current = nullptr;
  return current;
}

template <class T>
class ThreadScope {
 public:
  explicit ThreadScope(T* value) : previous_(thread_current<T>()) {
    thread_current<T>() = value;
  }
  ~ThreadScope() { thread_current<T>() = previous_; }
  ThreadScope(const ThreadScope&) = delete;
  ThreadScope& operator=(const ThreadScope&) = delete;

 private:
  T* previous_;
};

using ArenaScope = ThreadScope<PrefaultArena>;
using PagesScope = ThreadScope<RecycledPages>;
inline PrefaultArena* current_arena() { return thread_current<PrefaultArena>(); }
inline RecycledPages* current_pages() { return thread_current<RecycledPages>(); }

// CGAL_ALLOCATOR(T): std::allocator, except for large blocks while an arena is active.
template <class T>
struct ArenaAllocator {
  using value_type = T;
  ArenaAllocator() noexcept = default;
  template <class U>
  ArenaAllocator(const ArenaAllocator<U>&) noexcept {}
  template <class U>
  struct rebind {
    using other = ArenaAllocator<U>;
  };

  T* allocate(std::size_t count) {
    const std::size_t bytes = count * sizeof(T);
    if (PrefaultArena* a = current_arena(); a != nullptr && bytes >= kArenaMinBytes)
      if (void* p = a->allocate(bytes)) return static_cast<T*>(p);
    return std::allocator<T>().allocate(count);
  }
  void deallocate(T* p, std::size_t count) noexcept {
    if (PrefaultArena* a = current_arena(); a != nullptr && a->owns(p)) return;
    std::allocator<T>().deallocate(p, count);
  }
  template <class U>
  bool operator==(const ArenaAllocator<U>&) const noexcept {
    return true;
  }
  template <class U>
  bool operator!=(const ArenaAllocator<U>&) const noexcept {
    return false;
  }
};

}  // namespace as3d

#define CGAL_ALLOCATOR(T) ::as3d::ArenaAllocator<T>
