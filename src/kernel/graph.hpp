// graph.hpp -- connected components of an undirected graph given as a list of links, by
// union-find (path halving, the smaller root wins): one pass over the links and one over the
// nodes, no sort, no adjacency matrix.  The labels are the components ranked by their smallest
// node, i.e. exactly the labels of scipy.sparse.csgraph.connected_components(directed=False);
// Kruskal's spanning forest over links in a given order; and the stable argsort of weights
// that feeds it (a radix sort).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "buffer.hpp"
#include "classify.hpp"

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

namespace as3d {

// Disjoint sets over the caller's scratch parent[] of n entries (path halving; the smaller
// root wins, so every root is the smallest node of its set).
template <class L>
struct DisjointSets {
  L* parent;
  DisjointSets(L* p, std::int64_t n) : parent(p) {
    for (std::int64_t v = 0; v < n; ++v) parent[v] = L(v);
  }
  L find(L v) const {
    while (parent[v] != v) {
      parent[v] = parent[parent[v]];
      v = parent[v];
    }
    return v;
  }
  // Join the sets of x and y; false when they were one set already.
  bool unite(L x, L y) const {
    const L rx = find(x), ry = find(y);
    if (rx == ry) return false;
    if (rx < ry)
      parent[ry] = rx;
    else
      parent[rx] = ry;
    return true;
  }
};

// Link i's ends, checked to lie in [0, n).
inline void check_link(std::int64_t i, std::int64_t x, std::int64_t y, std::int64_t n) {
  if (x < 0 || x >= n || y < 0 || y >= n)
    throw std::invalid_argument("link " + std::to_string(i) + " has a node outside [0, " +
                                std::to_string(n) + ")");
}

// The components of the links that link(i, x, y) yields (true: link i joins x and y, both
// checked to lie in [0, n); false: link i is left out).  parent[] is the caller's scratch of n
// entries (any content on entry).  label[] receives the component of every node (0..count-1,
// ranked by smallest node); root[] (optional) the smallest node of every node's component.
template <class L, class Link>
std::int64_t label_links(std::int64_t n, std::int64_t m, const Link& link, L* parent,
                         std::int32_t* label, L* root) {
  const DisjointSets<L> sets(parent, n);
  for (std::int64_t i = 0; i < m; ++i) {
    std::int64_t x, y;
    if (!link(i, x, y)) continue;
    check_link(i, x, y, n);
    sets.unite(L(x), L(y));
  }
  // Roots are the smallest nodes of their sets, so a node's root is labelled before it.
  std::int64_t count = 0;
  for (std::int64_t v = 0; v < n; ++v) {
    const L r = sets.find(L(v));
    parent[v] = r;
    label[v] = r == L(v) ? std::int32_t(count++) : label[r];
    if (root) root[v] = r;
  }
  return count;
}

// Links a[i] -- b[i], all of them.
template <class I, class L>
std::int64_t label_components(std::int64_t n, const I* a, const I* b, std::int64_t m,
                              L* parent, std::int32_t* label, L* root) {
  auto link = [&](std::int64_t i, std::int64_t& x, std::int64_t& y) {
    x = std::int64_t(a[i]);
    y = std::int64_t(b[i]);
    return true;
  };
  return label_links(n, m, link, parent, label, root);
}

// The links ends[2 i] -- ends[2 i + 1] of the simplices in the alpha-complex at alpha -- those
// with mu < alpha, or rho < alpha when not attached (tables.py's classification) -- or, with
// complement, of those not in it; an end of -1 stands for node n - 1 (the outside, for the
// cells of the triangles).  One pass over the tables: no mask, no copy of the links.
template <class I, class L>
std::int64_t label_complex(std::int64_t n, const I* ends, const double* rho, const double* mu,
                           const bool* attached, std::int64_t m, double alpha, bool complement,
                           L* parent, std::int32_t* label, L* root) {
  auto link = [&](std::int64_t i, std::int64_t& x, std::int64_t& y) {
    const bool in = in_complex(attached[i], rho[i], mu[i], alpha);
    if (in == complement) return false;
    x = std::int64_t(ends[2 * i]);
    y = std::int64_t(ends[2 * i + 1]);
    if (x == -1) x = n - 1;
    if (y == -1) y = n - 1;
    return true;
  };
  return label_links(n, m, link, parent, label, root);
}

// One half-edge as the grouping by undirected edge sorts it: its larger end and its number.
template <class K>
struct HalfEdgeKey {
  K hi, h;
};

// The half-edges h = 0 .. m-1, whose ends ends(h, s, d) gives (in [0, nv)), grouped by
// undirected edge: ent[] the stable sort of the keys (min(s, d), max(s, d)), each entry the
// half-edge and its larger end, by a counting sort on the smaller end (start[] is scratch of
// nv + 1; it ends as the end of every vertex's bucket) and an insertion sort on the larger end
// within each (small) bucket.  K: uint32 when everything fits (halves the scatter's traffic).
template <class K, class Ends>
void group_by_edge(std::int64_t nv, std::int64_t m, const Ends& ends, std::int64_t* start,
                   HalfEdgeKey<K>* ent) {
  for (std::int64_t v = 0; v <= nv; ++v) start[v] = 0;
  for (std::int64_t h = 0; h < m; ++h) {
    std::int64_t s, d;
    ends(h, s, d);
    ++start[(s < d ? s : d) + 1];
  }
  for (std::int64_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  for (std::int64_t h = 0; h < m; ++h) {
    std::int64_t s, d;
    ends(h, s, d);
    ent[start[s < d ? s : d]++] = {K(s < d ? d : s), K(h)};
  }
  std::int64_t begin = 0;
  for (std::int64_t v = 0; v < nv; ++v) {
    const std::int64_t end = start[v];
    for (std::int64_t i = begin + 1; i < end; ++i) {  // stable: buckets hold a dozen entries
      const HalfEdgeKey<K> e = ent[i];
      std::int64_t j = i - 1;
      while (j >= begin && ent[j].hi > e.hi) {
        ent[j + 1] = ent[j];
        --j;
      }
      ent[j + 1] = e;
    }
    begin = end;
  }
}

// The half-edges of a triangle mesh grouped by undirected edge: order[] receives the
// permutation that sorts the keys (min(src, dst), max(src, dst)) stably -- the same as numpy's
// argsort(min * n + max, kind="stable") -- by group_by_edge.  start[] is scratch of n + 1
// entries.
template <class I>
void edge_order(std::int64_t n, const I* src, const I* dst, std::int64_t m,
                std::int64_t* start, std::int64_t* order) {
  for (std::int64_t h = 0; h < m; ++h) {
    const std::int64_t s = std::int64_t(src[h]), d = std::int64_t(dst[h]);
    if (s < 0 || s >= n || d < 0 || d >= n)
      throw std::invalid_argument("half-edge " + std::to_string(h) + " has a vertex outside [0, " +
                                  std::to_string(n) + ")");
  }
  Buf<HalfEdgeKey<std::int64_t>> ent(std::size_t(m), 0);
  auto ends = [&](std::int64_t h, std::int64_t& s, std::int64_t& d) {
    s = std::int64_t(src[h]);
    d = std::int64_t(dst[h]);
  };
  group_by_edge(n, m, ends, start, ent.data());
  for (std::int64_t i = 0; i < m; ++i) order[i] = ent[i].h;
}

// An unsigned key that sorts like the double x (or -x): -0.0 as +0.0, and every NaN after
// +inf, in input order among themselves -- numpy's order for a stable sort.
inline std::uint64_t weight_key(double x, bool negate) {
  if (negate) x = -x;
  if (x != x) return ~std::uint64_t(0);
  if (x == 0.0) x = 0.0;
  std::uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return (u >> 63) ? ~u : (u | (std::uint64_t(1) << 63));
}

// The weight back from its key (NaN for the key of a NaN; -0.0 comes back as 0.0).
inline double weight_of_key(std::uint64_t k, bool negate) {
  const std::uint64_t u = (k >> 63) ? (k & ~(std::uint64_t(1) << 63)) : ~k;
  double x;
  std::memcpy(&x, &u, sizeof x);
  return negate ? -x : x;
}

// Records of the radix sort (packed: 12 bytes moved per entry and pass for a row, 16 for a
// link of int32 ends): the key, and what travels with it.
#pragma pack(push, 1)
template <class Idx>
struct KeyRow {
  std::uint64_t key;
  Idx row;
};
template <class L>
struct KeyLink {
  std::uint64_t key;
  L a, b;
};
#pragma pack(pop)

// Run body(c) for the chunks c = 0 .. chunks-1, on TBB threads when the kernel has TBB.
template <class F>
void for_chunks(int chunks, const F& body) {
#ifdef CGAL_LINKED_WITH_TBB
  tbb::parallel_for(0, chunks, [&](int c) { body(c); });
#else
  for (int c = 0; c < chunks; ++c) body(c);
#endif
}

// Contiguous chunks of n entries, one per thread from 2**16 entries up.
struct Chunks {
  std::size_t n, step;
  int count = 1;
  explicit Chunks(std::size_t n_) : n(n_) {
#ifdef CGAL_LINKED_WITH_TBB
    if (n >= (std::size_t(1) << 16)) count = std::max(1, tbb::this_task_arena::max_concurrency());
#endif
    step = (n + std::size_t(count) - 1) / std::size_t(count);
  }
  std::size_t lo(int c) const { return std::min(n, std::size_t(c) * step); }
  std::size_t hi(int c) const { return std::min(n, std::size_t(c + 1) * step); }
};

// Sort the records a[0..n) stably by key.  A least-significant-digit radix sort, in digits of
// 11, 11 and 10 bits, of the 32 key bits from the highest bit where the keys differ down (bits
// above it are the same in every key), over contiguous chunks (one per thread: a chunk's
// histogram gives its entries their places behind those of the chunks before it, so the sort
// stays stable); then the runs that share those 32 bits (a few entries each, for weights) are
// sorted stably by the whole key.  A digit that every key shares costs no pass.  (Measured on
// 1.34e7 random weights, one thread, loaded machine: 0.94 s; all 64 bits in 8-bit digits
// 1.1-1.4 s, in 11-bit 1.6 s, in 16-bit 1.7 s; one 16-bit MSD pass then std::sort per bucket
// 2.0 s; numpy's quicksort argsort 1.8-3 s in the same conditions.)
template <class R>
void radix_sort_records(Buf<R>& a, const Chunks& ch) {
  const std::size_t n = ch.n;
  const int chunks = ch.count;
  std::vector<std::uint64_t> kmin(std::size_t(chunks), ~std::uint64_t(0)),
      kmax(std::size_t(chunks), 0);
  for_chunks(chunks, [&](int c) {
    std::uint64_t mn = ~std::uint64_t(0), mx = 0;
    for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) {
      mn = std::min(mn, a[i].key);
      mx = std::max(mx, a[i].key);
    }
    kmin[std::size_t(c)] = mn;
    kmax[std::size_t(c)] = mx;
  });
  const std::uint64_t differ =
      *std::min_element(kmin.begin(), kmin.end()) ^ *std::max_element(kmax.begin(), kmax.end());
  int top = 0;
  while (top < 63 && (differ >> (top + 1)) != 0) ++top;
  const int shift = std::max(0, top - 31);  // the sort key: bits shift .. shift + 31
  constexpr int kWidth[3] = {11, 11, 10};
  constexpr std::size_t kMaxBuckets = std::size_t(1) << 11;
  std::vector<std::size_t> count(std::size_t(chunks) * kMaxBuckets), place(count.size());
  Buf<R> b;
  for (int p = 0, bit = shift; p < 3; bit += kWidth[p], ++p) {
    const std::size_t buckets = std::size_t(1) << kWidth[p];
    const std::uint64_t mask = buckets - 1;
    for_chunks(chunks, [&](int c) {
      std::size_t* h = count.data() + std::size_t(c) * kMaxBuckets;
      std::fill(h, h + buckets, std::size_t(0));
      for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) ++h[(a[i].key >> bit) & mask];
    });
    std::size_t sum = 0;  // bucket d of chunk c starts after bucket d of the chunks before c
    bool shared = false;
    for (std::size_t d = 0; d < buckets; ++d) {
      const std::size_t first = sum;
      for (int c = 0; c < chunks; ++c) {
        place[std::size_t(c) * kMaxBuckets + d] = sum;
        sum += count[std::size_t(c) * kMaxBuckets + d];
      }
      shared = shared || sum - first == n;
    }
    if (shared) continue;
    // malloc'ed, not value-initialised: a fresh page costs as much as a pass here.
    if (!b.data()) b = Buf<R>(n, 0);
    for_chunks(chunks, [&](int c) {
      std::size_t* at = place.data() + std::size_t(c) * kMaxBuckets;
      for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) b[at[(a[i].key >> bit) & mask]++] = a[i];
    });
    std::swap(a, b);
  }
  if (shift > 0) {  // runs that share the 32 sorted bits, in input order: by the whole key
    auto before = [](const R& x, const R& y) { return x.key < y.key; };
    for (std::size_t i = 0; i < n;) {
      const std::uint64_t run = a[i].key >> shift;
      std::size_t j = i + 1;
      while (j < n && (a[j].key >> shift) == run) ++j;
      if (j - i > 1) std::stable_sort(a.data() + i, a.data() + j, before);
      i = j;
    }
  }
}

// The stable argsort of w (ascending, or of -w when descending): order[] receives exactly
// numpy's argsort(w or -w, kind="stable").  Idx: the type of the rows carried (uint32 below
// 2**32 entries).
template <class Idx>
void argsort_weights(const double* w, std::int64_t m, bool descending, std::int64_t* order) {
  const Chunks ch{std::size_t(m)};
  Buf<KeyRow<Idx>> a(ch.n, 0);
  for_chunks(ch.count, [&](int c) {
    for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) {
      a[i].key = weight_key(w[i], descending);
      a[i].row = Idx(i);
    }
  });
  radix_sort_records(a, ch);
  for_chunks(ch.count, [&](int c) {
    for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) order[i] = std::int64_t(a[i].row);
  });
}

// Kruskal's minimum (or, descending, maximum) spanning forest of the links
// ends[2 i] -- ends[2 i + 1] with weights w[i], an end of -1 standing for node n - 1 (parallel
// links allowed: only the first in weight order can join two components).  The links are
// sorted with their ends (radix_sort_records: the union-find then reads them in memory order),
// taken in the order of numpy's stable argsort of w (or -w), and the forest's links written to
// fw, fa, fb (room for n - 1) in the order taken; returns their number.
template <class I, class L>
std::int64_t weighted_forest(std::int64_t n, const I* ends, const double* w, std::int64_t m,
                             bool descending, L* parent, double* fw, L* fa, L* fb) {
  const Chunks ch{std::size_t(m)};
  Buf<KeyLink<L>> a(ch.n, 0);
  for_chunks(ch.count, [&](int c) {
    for (std::size_t i = ch.lo(c); i < ch.hi(c); ++i) {
      std::int64_t x = std::int64_t(ends[2 * i]), y = std::int64_t(ends[2 * i + 1]);
      if (x == -1) x = n - 1;
      if (y == -1) y = n - 1;
      check_link(std::int64_t(i), x, y, n);
      a[i] = KeyLink<L>{weight_key(w[i], descending), L(x), L(y)};
    }
  });
  radix_sort_records(a, ch);
  const DisjointSets<L> sets(parent, n);
  std::int64_t k = 0;
  for (std::size_t s = 0; s < ch.n && k + 1 < n; ++s) {
    if (!sets.unite(a[s].a, a[s].b)) continue;
    fw[k] = weight_of_key(a[s].key, descending);
    fa[k] = a[s].a;
    fb[k] = a[s].b;
    ++k;
  }
  return k;
}

// The solid graph: cells linked through their inner triangles (tt[2 i], tt[2 i + 1], the second
// -1 on the hull: no link), a link weighted max(rho_a, rho_b) (both cells in the shape).  The
// links up to floor are contracted first (one union-find pass, no sort); the later ones are
// sorted with their ends and Kruskal continues on the same sets.  Returns the number of
// components after the contraction (every cell a node); forest[] receives the weights of the
// links Kruskal took, ascending (a minimum spanning forest of the contracted graph).
template <class I, class L>
std::int64_t solid_forest(std::int64_t n, const I* tt, const double* rho, std::int64_t m,
                          double floor, L* parent, std::vector<double>& forest) {
  const DisjointSets<L> sets(parent, n);
  std::int64_t late = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    const std::int64_t x = std::int64_t(tt[2 * i]), y = std::int64_t(tt[2 * i + 1]);
    if (y == -1) continue;
    check_link(i, x, y, n);
    const double w = std::max(rho[x], rho[y]);
    if (w <= floor)
      sets.unite(L(x), L(y));
    else
      ++late;
  }
  std::int64_t count = 0;
  for (std::int64_t v = 0; v < n; ++v) count += sets.find(L(v)) == L(v);
  const Chunks ch{std::size_t(late)};
  Buf<KeyLink<L>> a(ch.n, 0);
  std::size_t k = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    const std::int64_t x = std::int64_t(tt[2 * i]), y = std::int64_t(tt[2 * i + 1]);
    if (y == -1) continue;
    const double w = std::max(rho[x], rho[y]);
    if (w > floor) a[k++] = KeyLink<L>{weight_key(w, false), L(x), L(y)};
  }
  radix_sort_records(a, ch);
  forest.clear();
  for (std::size_t s = 0; s < ch.n; ++s)
    if (sets.unite(a[s].a, a[s].b)) forest.push_back(weight_of_key(a[s].key, false));
  return count;
}

// Per node, the smallest value of the rows (of `cols` nodes each) that hold it: out[v] =
// min(values[r] for the rows r with v among cells[r, :]), inf for a node in no row.
template <class I>
void min_per_node(std::int64_t n, const I* cells, std::int64_t rows, int cols,
                  const double* values, double* out) {
  for (std::int64_t v = 0; v < n; ++v) out[v] = std::numeric_limits<double>::infinity();
  for (std::int64_t r = 0; r < rows; ++r) {
    const double x = values[r];
    for (int c = 0; c < cols; ++c) {
      const std::int64_t v = std::int64_t(cells[r * cols + c]);
      if (v < 0 || v >= n)
        throw std::invalid_argument("row " + std::to_string(r) + " has a node outside [0, " +
                                    std::to_string(n) + ")");
      if (x < out[v]) out[v] = x;
    }
  }
}

}  // namespace as3d
