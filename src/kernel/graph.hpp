// graph.hpp -- connected components of an undirected graph given as a list of links, by
// union-find (path halving, the smaller root wins): one pass over the links and one over the
// nodes, no sort, no adjacency matrix.  The labels are the components ranked by their smallest
// node, i.e. exactly the labels of scipy.sparse.csgraph.connected_components(directed=False);
// and Kruskal's spanning forest over links in a given order.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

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

// parent[] is the caller's scratch of n entries (any content on entry).  label[] receives the
// component of every node (0..count-1, ranked by smallest node); root[] (optional) the smallest
// node of every node's component.  Links a[i] -- b[i] with both ends in [0, n), else throws.
template <class I, class L>
std::int64_t label_components(std::int64_t n, const I* a, const I* b, std::int64_t m,
                              L* parent, std::int32_t* label, L* root) {
  const DisjointSets<L> sets(parent, n);
  for (std::int64_t i = 0; i < m; ++i) {
    const std::int64_t x = std::int64_t(a[i]), y = std::int64_t(b[i]);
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

// Kruskal: the links taken in the sequence order[0], order[1], ... (the caller sorts them by
// weight); keep[i] is set for the links that join two components (a spanning forest, minimum
// for the order's weights).  parent[] is scratch of n entries.
template <class I, class O, class L>
void spanning_forest(std::int64_t n, const I* a, const I* b, std::int64_t m, const O* order,
                     L* parent, bool* keep) {
  const DisjointSets<L> sets(parent, n);
  for (std::int64_t i = 0; i < m; ++i) keep[i] = false;
  for (std::int64_t s = 0; s < m; ++s) {
    const std::int64_t i = std::int64_t(order[s]);
    if (i < 0 || i >= m)
      throw std::invalid_argument("order[" + std::to_string(s) + "] is not a link index");
    const std::int64_t x = std::int64_t(a[i]), y = std::int64_t(b[i]);
    check_link(i, x, y, n);
    keep[i] = sets.unite(L(x), L(y));
  }
}

// The half-edges of a triangle mesh grouped by undirected edge: order[] receives the
// permutation that sorts the keys (min(src, dst), max(src, dst)) stably -- the same as numpy's
// argsort(min * n + max, kind="stable") -- by a counting sort on the smaller end and a stable
// sort on the larger end within each (small) bucket.  start[] is scratch of n + 1 entries.
template <class I>
void edge_order(std::int64_t n, const I* src, const I* dst, std::int64_t m,
                std::int64_t* start, std::int64_t* order) {
  for (std::int64_t v = 0; v <= n; ++v) start[v] = 0;
  for (std::int64_t h = 0; h < m; ++h) {
    const std::int64_t s = std::int64_t(src[h]), d = std::int64_t(dst[h]);
    if (s < 0 || s >= n || d < 0 || d >= n)
      throw std::invalid_argument("half-edge " + std::to_string(h) + " has a vertex outside [0, " +
                                  std::to_string(n) + ")");
    ++start[(s < d ? s : d) + 1];
  }
  for (std::int64_t v = 0; v < n; ++v) start[v + 1] += start[v];
  for (std::int64_t h = 0; h < m; ++h) {
    const std::int64_t s = std::int64_t(src[h]), d = std::int64_t(dst[h]);
    order[start[s < d ? s : d]++] = h;
  }
  // start[v] is now the end of bucket v (= the beginning of bucket v + 1).
  std::int64_t begin = 0;
  for (std::int64_t v = 0; v < n; ++v) {
    const std::int64_t end = start[v];
    // insertion sort by the larger end: stable, and buckets hold a dozen half-edges
    for (std::int64_t i = begin + 1; i < end; ++i) {
      const std::int64_t h = order[i];
      const std::int64_t key = std::int64_t(src[h] < dst[h] ? dst[h] : src[h]);
      std::int64_t j = i - 1;
      while (j >= begin) {
        const std::int64_t g = order[j];
        const std::int64_t kg = std::int64_t(src[g] < dst[g] ? dst[g] : src[g]);
        if (kg <= key) break;
        order[j + 1] = g;
        --j;
      }
      order[j + 1] = h;
    }
    begin = end;
  }
}

}  // namespace as3d
