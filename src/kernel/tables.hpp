// tables.hpp -- the Edelsbrunner-Muecke spectrum tables from a CGAL Delaunay triangulation.
//
// One call, `compute(points, ...)`, triangulates the points with CGAL
// (Exact_predicates_inexact_constructions_kernel) and derives every table of the alpha spectrum
// (the model of the R package alphashape3d): tetrahedra, triangles, edges and vertices with rho
// (circumradius; tets also their volume), mu and Mu (the ends of the interval where the simplex
// is on the boundary),
// `on_hull` and `attached`.
//
// The triangulation type is a template parameter of `triangulate` only: it is the one phase
// that touches CGAL's data structure; every later pass reads the tetrahedron tables (vertices
// and neighbours), so another triangulation with the same cell/vertex `info()` (e.g. a regular
// triangulation for weighted points) drops in there; its radii would need the weighted
// formulas of geometry.hpp.
//
// Index columns are int32 while every count fits (Tables<std::int32_t>), int64 beyond or on
// request (`wide`): the type is chosen once the insertion has counted the cells and the hull
// facets, so F and E are known before any table is allocated.
//
// Memory plan (it sets the order of the work): the returned tables alone take about 1.24 GiB
// at n = 1e6 (uniform points; 1.85 GiB with int64 indices), so the CGAL triangulation is
// converted to the tetrahedron tables (vertices + neighbours) and destroyed before the
// triangle and edge tables are allocated.  Beside threaded tables, the sequential insertion's
// memory is faulted in ahead of it by a helper thread, and once the triangulation is destroyed
// the same pages hold the first table buffers (arena.hpp): fewer page faults on the critical
// path, the same peak.
// Triangles and edges are then derived from the tables: triangle ids by a prefix sum over the
// faces each tet "owns" (neighbour -1 or of larger id), edges by walking around each edge once
// (a 6-bit mark per tet).  Vertices are renumbered along one Hilbert curve and tets sorted by
// their lowest vertex, so that these passes read memory that is close together.
//
// Interrupts: `compute` calls `checkpoint()` from the calling thread every ~0.2 s of the
// insertion and between phases; bindings.cpp makes it check Python's signals (Ctrl-C) and
// throw, which unwinds and frees everything.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "arena.hpp"  // before the CGAL headers (CGAL_ALLOCATOR)

#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Delaunay_triangulation_cell_base_3.h>
#include <CGAL/Spatial_sort_traits_adapter_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <CGAL/Hilbert_sort_3.h>
#include <CGAL/Hilbert_policy_tags.h>
#include <CGAL/property_map.h>
#include <CGAL/spatial_sort.h>

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/scalable_allocator.h>
#include <tbb/task_arena.h>
#endif

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "buffer.hpp"
#include "geometry.hpp"
#include "timing.hpp"

namespace as3d {

using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::int64_t, K>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<std::int64_t, K,
                                                     CGAL::Delaunay_triangulation_cell_base_3<K>>;
using SeqTds = CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Sequential_tag>;
using SeqDT = CGAL::Delaunay_triangulation_3<K, SeqTds>;
#ifdef CGAL_LINKED_WITH_TBB
using ParTds = CGAL::Triangulation_data_structure_3<Vb, Cb, CGAL::Parallel_tag>;
using ParDT = CGAL::Delaunay_triangulation_3<K, ParTds>;
constexpr bool kHaveTbb = true;
#else
constexpr bool kHaveTbb = false;
#endif

// `parallel=None` (auto): the table passes run on TBB threads from this many points up; the
// triangulation stays sequential (see docs/performance_kernel.md: CGAL's parallel insertion
// pays on an idle machine and loses badly when another process competes for the cores).
// `parallel=True` makes both parallel.
constexpr std::int64_t kParallelTablesThreshold = 20000;
constexpr std::int64_t kParallelTriangulationThreshold = std::numeric_limits<std::int64_t>::max();
// Cells of the lock grid per axis for the parallel insertion (CGAL's examples use 50).
constexpr int kLockGrid = 50;
// The insertion calls checkpoint() after this many points when `kCheckSeconds` have passed
// (a clock read per 4096 insertions costs nothing; at ~4 us per insertion that is ~16 ms).
constexpr std::size_t kCheckEvery = 4096;
constexpr double kCheckSeconds = 0.2;

// At most this many bytes per point of the insertion's memory are faulted in ahead of it
// (arena.hpp; a triangulation of uniform points takes about 585: cells of 80 bytes, ~6.8 per
// point, and vertices of 48).  Beyond, blocks come from std::allocator.  The reservation is
// address space only, but counts against a `ulimit -v` while the insertion runs.
constexpr std::size_t kArenaBytesPerPoint = 1024;
// The helper stays this many bytes per point ahead of the insertion (2..64 MiB; the insertion
// takes ~120 MiB/s, the helper faults in pages ~10x faster).
constexpr std::size_t kArenaAheadPerPoint = 64;
// The kept range's reservation (keep_pages): the tables of uniform points take about 1,330
// bytes per point with int32 indices and 2,200 with int64; what does not fit comes from malloc.
constexpr std::size_t kKeptBytesPerPoint = 3072;
// Chunks of the cells' counting sort: one per thread, at most 8 (each holds n counts, 8 bytes
// per point per chunk while the triangulation lives: below the peak of the table passes).
inline std::int64_t sort_chunks() {
#ifdef CGAL_LINKED_WITH_TBB
  return std::clamp<std::int64_t>(tbb::this_task_arena::max_concurrency(), 1, 8);
#else
  return 1;
#endif
}
// Called from the calling thread between steps; may throw to abandon the computation.
using Checkpoint = std::function<void()>;

// Index columns are int32 when every count (points, cells, triangles, edges) is at most this,
// int64 otherwise (or when the caller asks for wide indices): the contract of
// alphashape3d_plugins.backends.contract.index_dtype.  Arithmetic on indices is int64
// throughout (rows are read into int64 locals); only the stored columns are narrow.
constexpr std::int64_t kMaxCount32 = std::numeric_limits<std::int32_t>::max();

// The counts and statistics of a computation (everything but the tables).
struct Stats {
  std::int64_t n = 0, T = 0, F = 0, E = 0;
  std::int64_t tri_exact = 0, edge_exact = 0;  // attached tests left to CGAL by the filter
  RadiusStats tet_radius, tri_radius;          // radii solved in long double / exactly
  PhaseTimes times;
  PhaseTimer timer(Phase p) { return times.timer(p); }
  bool parallel_triangulation = false, parallel_tables = false;
  double arena_mib = 0;  // MiB of the insertion's blocks from arena.hpp
  bool arena_kept = false;  // the arena was the kept range (keep_pages)
  // Wall seconds of the table passes' single-threaded steps (renumbering, the counting sort
  // of the cells, the face-id prefix sum, the vertex reductions): Amdahl's serial part.
  double serial_tables = 0;
};

// The tables with index columns of type I (int32 or int64).
template <class I>
struct Tables : Stats {
  using Index = I;
  Buf<I> tet_v, tet_n;
  Buf<double> tet_rho, tet_vol;
  Buf<I> tri_v, tri_t, tri_o;
  Buf<bool> tri_hull, tri_att;
  Buf<double> tri_rho, tri_mu, tri_Mu;
  Buf<I> edge_v;
  Buf<bool> edge_hull, edge_att;
  Buf<double> edge_rho, edge_mu, edge_Mu;
  Buf<bool> vert_hull;
  Buf<double> vert_mu, vert_Mu;
};
using AnyTables = std::variant<Tables<std::int32_t>, Tables<std::int64_t>>;

// ------------------------------------------------------------------------------------------
// Small helpers over the tables.

template <class Body>
void for_range(std::int64_t n, bool parallel, const Body& body, std::int64_t grain = 4096) {
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel) {
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n, std::size_t(grain)),
                      [&](const tbb::blocked_range<std::int64_t>& r) { body(r.begin(), r.end()); });
    return;
  }
#endif
  (void)parallel;
  body(std::int64_t(0), n);
}

// The local index of x in a row that holds it (branch-free: the callers know it is there;
// a data-dependent branch here mispredicts about half the time).
template <class I>
inline int find4(const I* row, std::int64_t x) {
  return (row[1] == x) + 2 * (row[2] == x) + 3 * (row[3] == x);
}

// popcount of a 4-bit face mask (no -mpopcnt in portable builds)
constexpr std::uint8_t kPop4[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

constexpr int kEdgeIndex[4][4] = {{-1, 0, 1, 2}, {0, -1, 3, 4}, {1, 3, -1, 5}, {2, 4, 5, -1}};
constexpr int kEdgeEnds[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};

// ------------------------------------------------------------------------------------------
// Phase 1: CGAL triangulation -> tetrahedron tables.  The triangulation dies on return.
//
// Internally vertices are numbered by their rank along a Hilbert curve (a sort after the
// insertion), and tets are sorted by their lowest-rank vertex (a counting sort).  Neighbouring
// simplices then sit close in memory, which is what makes the table passes below
// cache-friendly.  `perm[rank]` maps back to the input row.

struct Work {
  std::vector<std::int64_t> perm;  // rank -> input row
  std::vector<double> Pl;          // coordinates in rank order, (n, 3)
  // rank -> whether the vertex is in the caller's core (empty: no core given, every simplex
  // is computed).  With a core, only the simplices with a vertex in it are: the others'
  // rows keep their vertices, cells and hull flags, with placeholder values (see `spectrum`).
  std::vector<std::uint8_t> core;
  const std::uint8_t* core_or_null() const { return core.empty() ? nullptr : core.data(); }
};

// The value of the intervals (and radii) of the simplices not computed (no vertex in the core).
constexpr double kNotComputed = std::numeric_limits<double>::infinity();

// Whether a simplex with these vertices (ranks) is computed: C is Work::core_or_null().
template <class... V>
inline bool wanted(const std::uint8_t* C, V... v) {
  return C == nullptr || (C[v] || ...);
}

// w.Pl from the points and w.perm.
inline void rank_coordinates(const double* P, std::int64_t n, Work& w) {
  w.Pl.resize(3 * std::size_t(n));
  for (std::int64_t r = 0; r < n; ++r)
    std::memcpy(&w.Pl[3 * std::size_t(r)], P + 3 * w.perm[std::size_t(r)], 3 * sizeof(double));
}

// The input rows in the order of one Hilbert curve through the points (not CGAL's insertion
// order, which is multi-scale: rounds of Hilbert-sorted subsets, so that consecutive ranks of
// the early rounds are far apart).  Tets sorted by their lowest rank then sit near their
// neighbours in every table pass.  The middle policy (splits at the box's middle, no
// nth_element) and no random shuffle: only locality matters here.
inline void hilbert_order(const double* P, std::int64_t n, std::vector<std::int64_t>& order_out) {
  std::vector<Point> pts(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = pt(P + 3 * i);
  std::vector<std::size_t> order(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  using HTraits = CGAL::Spatial_sort_traits_adapter_3<K, CGAL::Pointer_property_map<Point>::type>;
  CGAL::Hilbert_sort_3<HTraits, CGAL::Hilbert_sort_middle_policy, CGAL::Sequential_tag>(
      HTraits(CGAL::make_property_map(pts)))(order.begin(), order.end());
  order_out.resize(std::size_t(n));
  for (std::size_t k = 0; k < order.size(); ++k) order_out[k] = std::int64_t(order[k]);
}

// Joins a thread on every way out (an interrupt unwinds through here).
struct Joiner {
  std::thread t;
  std::exception_ptr error;
  ~Joiner() {
    if (t.joinable()) t.join();
  }
};

// Writes the finite cells' rows (vertices as ranks, neighbours as cell ids) at their ids.
// Cells read in memory order, rows written at their ids: a read of a cell in id order would
// be a cache miss per cell (ids follow the Hilbert curve, memory the insertion).
template <class I, class Cells>
void write_tets(Tables<I>& out, const Cells& cells, std::int64_t T, bool par) {
  out.tet_v = Buf<I>(std::size_t(T), 4);
  out.tet_n = Buf<I>(std::size_t(T), 4);
  I* const V = out.tet_v.data();
  I* const N = out.tet_n.data();
  for_range(T, par, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t k = b; k < e; ++k) {
      const auto c = cells[std::size_t(k)];
      const std::int64_t t = c->info();
      I* const vr = V + 4 * t;
      I* const nr = N + 4 * t;
      for (int i = 0; i < 4; ++i) {
        vr[i] = I(c->vertex(i)->info());  // rank for now; input row at the end
        nr[i] = I(c->neighbor(i)->info());
      }
    }
  });
}

// The index type of the tables: int32 unless a count exceeds kMaxCount32 or `wide`.
inline bool needs_wide(std::int64_t n, std::int64_t T, std::int64_t F, std::int64_t E) {
  return std::max({n, T, F, E}) > kMaxCount32;
}

// `fill(T, H, cells)` is called while the triangulation lives, with the number of finite
// cells, the number of hull facets (so F = (4T + H) / 2 is known before any triangle) and the
// finite cells with info() = their id; it chooses the index type and writes the cell rows.
template <class DT, class Fill>
void triangulate(const double* P, std::int64_t n, Stats& out, Work& w, bool par_tables,
                 PrefaultArena* arena, const Checkpoint& checkpoint, Fill&& fill) {
  Joiner hilbert;  // declared first: joined after everything else has unwound
  bool hilbert_done = false;
  std::vector<std::pair<Point, std::int64_t>> input;
  input.reserve(std::size_t(n));
  for (std::int64_t i = 0; i < n; ++i) input.emplace_back(pt(P + 3 * i), i);

  checkpoint();
  PhaseTimer tm = out.timer(kTriangulation);
  // The sequential insertion's blocks come from memory faulted in ahead of it (`arena`, the
  // caller's; null: std::allocator).  The scope is declared before the triangulation, so the
  // triangulation gives its blocks back to the arena when it is destroyed here.
  ArenaScope arena_scope(arena);
  DT dt;
  double last_check = now();
  auto maybe_check = [&]() {
    const double t = now();
    if (t - last_check >= kCheckSeconds) {
      checkpoint();
      last_check = now();
    }
  };
#ifdef CGAL_LINKED_WITH_TBB
  if constexpr (std::is_same_v<DT, ParDT>) {
    CGAL::Bbox_3 box;
    for (const auto& pr : input) box += pr.first.bbox();
    typename ParDT::Lock_data_structure lock(box, kLockGrid);
    dt.set_lock_data_structure(&lock);
    // In pieces (each spatially sorted and inserted in parallel by CGAL), so that an interrupt
    // is seen between them; the input order is random enough for each piece to span the box.
    const std::size_t piece = std::max<std::size_t>(65536, std::size_t(n) / 8);
    try {
      for (std::size_t b = 0; b < std::size_t(n); b += piece) {
        const std::size_t e = std::min(std::size_t(n), b + piece);
        dt.insert(input.begin() + std::ptrdiff_t(b), input.begin() + std::ptrdiff_t(e));
        maybe_check();
      }
    } catch (...) {
      dt.set_lock_data_structure(nullptr);
      throw;
    }
    dt.set_lock_data_structure(nullptr);
  } else
#endif
  {
    // What CGAL's insert(first, last) with info does (a Hilbert sort, then one insertion per
    // point from the previous vertex), in the same order so the triangulation is the same,
    // with a look at the clock every kCheckEvery points.
    std::vector<std::size_t> order(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    using Traits = CGAL::Spatial_sort_traits_adapter_3<K, CGAL::Pointer_property_map<Point>::type>;
    {
      std::vector<Point> pts(static_cast<std::size_t>(n));
      for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = input[i].first;
      // On threads when the tables are (the same order either way: the Hilbert recursion
      // splits at the same medians; only the sub-ranges run in parallel).
#ifdef CGAL_LINKED_WITH_TBB
      if (par_tables)
        CGAL::spatial_sort<CGAL::Parallel_tag>(order.begin(), order.end(),
                                               Traits(CGAL::make_property_map(pts), K()));
      else
#endif
        CGAL::spatial_sort<CGAL::Sequential_tag>(order.begin(), order.end(),
                                                 Traits(CGAL::make_property_map(pts), K()));
    }
    checkpoint();  // the sort takes ~0.3 s per million points
    // With threaded tables the ranks' Hilbert sort (and the coordinates in rank order) run
    // beside the (sequential) insertion.
    if (par_tables) {
      hilbert.t = std::thread([&]() {
        try {
          hilbert_order(P, n, w.perm);
          rank_coordinates(P, n, w);
        } catch (...) {  // (bad_alloc) rethrown by the calling thread after the join
          hilbert.error = std::current_exception();
        }
      });
      hilbert_done = true;
    }
    typename DT::Vertex_handle hint;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto& pr = input[order[k]];
      hint = dt.insert(pr.first, hint);
      if (hint != typename DT::Vertex_handle()) hint->info() = pr.second;
      if ((k + 1) % kCheckEvery == 0) maybe_check();
    }
  }
  std::vector<std::pair<Point, std::int64_t>>().swap(input);
  if (arena) {
    arena->stop();
    out.arena_mib = double(arena->bytes_used()) / double(1 << 20);
  }
  if (hilbert.t.joinable()) hilbert.t.join();
  if (hilbert.error) std::rethrow_exception(hilbert.error);
  tm.stop();

  if (dt.dimension() < 3)
    throw std::invalid_argument("points: all points are coplanar (the Delaunay triangulation "
                                "has dimension " + std::to_string(dt.dimension()) + ", need 3)");
  if (std::int64_t(dt.number_of_vertices()) != n)
    throw std::invalid_argument(
        "points: " + std::to_string(n - std::int64_t(dt.number_of_vertices())) +
        " rows are exact duplicates of others (remove them first)");

  PhaseTimer tm2 = out.timer(kTetrahedra);
  double serial0 = now();
  // Ranks: the points' order along one Hilbert curve (hilbert_order, computed beside the
  // insertion when the tables are threaded).
  {
    if (!hilbert_done) hilbert_order(P, n, w.perm);
    std::vector<std::int64_t> rank_of(static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < std::size_t(n); ++k)
      rank_of[std::size_t(w.perm[k])] = std::int64_t(k);
    for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v)
      v->info() = rank_of[std::size_t(v->info())];
  }
  const auto inf_v = dt.infinite_vertex();
  // The finite cells in the container's (memory) order; the infinite ones (one per hull
  // facet) get info -1.
  std::vector<typename DT::Cell_handle> cells;
  cells.reserve(dt.tds().number_of_cells());
  std::int64_t H = 0;  // hull facets = infinite cells
  for (auto c = dt.all_cells_begin(); c != dt.all_cells_end(); ++c) {
    if (c->has_vertex(inf_v)) {
      c->info() = -1;
      ++H;
    } else {
      cells.push_back(c);
    }
  }
  const std::int64_t T = std::int64_t(cells.size());
  // Cell ids: a counting sort by key = lowest rank of the cell's vertices, stable (ties in
  // memory order).  The cells are cut into consecutive chunks, each counted on its own
  // (the key reads four vertices per cell: the costly part, on threads), and a chunk's cells
  // are numbered after those of earlier chunks with the same key: the same ids for any
  // number of chunks.
  const std::int64_t n_chunks =
      par_tables ? std::clamp<std::int64_t>(T / (1 << 14), 1, sort_chunks()) : 1;
  out.serial_tables += now() - serial0;
  std::vector<std::vector<std::int64_t>> count(static_cast<std::size_t>(n_chunks));
  auto chunk_range = [&](std::int64_t q) {
    return std::pair<std::int64_t, std::int64_t>(T * q / n_chunks, T * (q + 1) / n_chunks);
  };
  for_range(n_chunks, par_tables, [&](std::int64_t q0, std::int64_t q1) {
    for (std::int64_t q = q0; q < q1; ++q) {
      std::vector<std::int64_t>& cnt = count[std::size_t(q)];
      cnt.assign(std::size_t(n), 0);
      const auto [b, e] = chunk_range(q);
      for (std::int64_t j = b; j < e; ++j) {
        const auto c = cells[std::size_t(j)];
        std::int64_t k = c->vertex(0)->info();
        for (int i = 1; i < 4; ++i) k = std::min(k, c->vertex(i)->info());
        c->info() = k;
        ++cnt[std::size_t(k)];
      }
    }
  }, 1);
  // count[q][k] becomes the first id of chunk q's cells of key k
  serial0 = now();
  std::int64_t next = 0;
  for (std::int64_t k = 0; k < n; ++k)
    for (auto& cnt : count) {
      const std::int64_t m = cnt[std::size_t(k)];
      cnt[std::size_t(k)] = next;
      next += m;
    }
  out.serial_tables += now() - serial0;
  for_range(n_chunks, par_tables, [&](std::int64_t q0, std::int64_t q1) {
    for (std::int64_t q = q0; q < q1; ++q) {
      std::vector<std::int64_t>& cnt = count[std::size_t(q)];
      const auto [b, e] = chunk_range(q);
      for (std::int64_t j = b; j < e; ++j) {
        const auto c = cells[std::size_t(j)];
        c->info() = cnt[std::size_t(c->info())]++;
      }
    }
  }, 1);
  std::vector<std::vector<std::int64_t>>().swap(count);
  out.T = T;
  out.F = (4 * T + H) / 2;
  out.E = n + out.F - T - 1;  // Euler: n - E + F - T = 1
  fill(T, H, cells);
  tm2.stop();
}

// ------------------------------------------------------------------------------------------
// Phases 2-4 on the tables (vertex numbers are ranks until `finish`).

template <class I>
void tetra_radii(const Work& w, Tables<I>& out, bool par) {
  const double* P = w.Pl.data();
  const std::int64_t* perm = w.perm.data();
  const I* V = out.tet_v.data();
  out.tet_rho = Buf<double>(std::size_t(out.T), 0);
  out.tet_vol = Buf<double>(std::size_t(out.T), 0);
  double* R = out.tet_rho.data();
  double* Vol = out.tet_vol.data();
  const std::uint8_t* const C = w.core_or_null();
  for_range(out.T, par, [&](std::int64_t b, std::int64_t e) {
    RadiusStats st;
    for (std::int64_t t = b; t < e; ++t) {
      const I* v = V + 4 * t;
      if (!wanted(C, v[0], v[1], v[2], v[3])) {  // no vertex in the core
        R[t] = kNotComputed;
        Vol[t] = 0.0;
        continue;
      }
      // The radius is computed from the vertices in a canonical order (ascending input row,
      // the last two swapped when that order is negatively oriented, so the formula's
      // determinant stays positive), not in CGAL's: the same cell then gets the same bits in
      // every triangulation that holds it, e.g. in every tile of alphashape3d_plugins.tiled.
      std::int64_t rk[4] = {v[0], v[1], v[2], v[3]};
      bool odd = false;
      for (int i = 1; i < 4; ++i)
        for (int j = i; j > 0 && perm[rk[j - 1]] > perm[rk[j]]; --j) {
          std::swap(rk[j - 1], rk[j]);
          odd = !odd;
        }
      if (odd) std::swap(rk[2], rk[3]);
      // The volume from the same local coordinates (|det| / 6: positive but for rounding).
      double det6;
      R[t] = circumradius_tet(P + 3 * rk[0], P + 3 * rk[1], P + 3 * rk[2], P + 3 * rk[3], st,
                              &det6);
      Vol[t] = std::fabs(det6) / 6.0;
    }
    __atomic_fetch_add(&out.tet_radius.extended, st.extended, __ATOMIC_RELAXED);
    __atomic_fetch_add(&out.tet_radius.exact, st.exact, __ATOMIC_RELAXED);
  });
}

struct FaceIndex {
  // Triangle ids: tet t owns its face f when the neighbour there is -1 or has a larger id;
  // the owned faces of t get consecutive ids from first(t).  first(t) is stored as a 32-bit
  // offset from a 64-bit base per group of 2^16 tets (at most 4 * 2^16 faces per group).
  static constexpr int kGroupBits = 16;
  std::vector<std::uint8_t> own;    // bit f: t owns face f
  std::vector<std::uint32_t> rel;   // first(t) - base[t >> kGroupBits]
  std::vector<std::int64_t> base;

  std::int64_t first(std::int64_t t) const {
    return base[std::size_t(t >> kGroupBits)] + std::int64_t(rel[std::size_t(t)]);
  }
  void clear() {
    std::vector<std::uint8_t>().swap(own);
    std::vector<std::uint32_t>().swap(rel);
    std::vector<std::int64_t>().swap(base);
  }
};

// Sort three (input row, rank) pairs by input row.
inline void sort3(std::int64_t* idx, std::int64_t* rk) {
  if (idx[0] > idx[1]) std::swap(idx[0], idx[1]), std::swap(rk[0], rk[1]);
  if (idx[1] > idx[2]) std::swap(idx[1], idx[2]), std::swap(rk[1], rk[2]);
  if (idx[0] > idx[1]) std::swap(idx[0], idx[1]), std::swap(rk[0], rk[1]);
}

template <class I>
void triangles(const Work& w, Tables<I>& out, FaceIndex& fi, bool par) {
  const double* const P0 = w.Pl.data();
  const std::int64_t* const perm0 = w.perm.data();
  const std::int64_t T = out.T;
  const I* const V0 = out.tet_v.data();
  const I* const N = out.tet_n.data();
  const I* const N0 = N;
  const double* const R0 = out.tet_rho.data();
  const std::uint8_t* const C0 = w.core_or_null();
  const double serial0 = now();
  fi.own.resize(std::size_t(T));
  fi.rel.resize(std::size_t(T));
  fi.base.resize(std::size_t(T >> FaceIndex::kGroupBits) + 1);
  // Each group of 2^16 tets counts its own faces (on threads), then one short prefix sum over
  // the groups gives their bases.
  const std::int64_t n_groups = std::int64_t(fi.base.size());
  std::vector<std::int64_t> group_faces(std::size_t(n_groups), 0);
  for_range(n_groups, par, [&](std::int64_t g0, std::int64_t g1) {
    for (std::int64_t g = g0; g < g1; ++g) {
      const std::int64_t lo = g << FaceIndex::kGroupBits;
      const std::int64_t hi = std::min(T, (g + 1) << FaceIndex::kGroupBits);
      std::uint32_t k = 0;
      for (std::int64_t t = lo; t < hi; ++t) {
        const I* nb = N + 4 * t;
        std::uint8_t m = 0;
        for (int f = 0; f < 4; ++f)
          if (nb[f] < 0 || nb[f] > t) m |= std::uint8_t(1u << f);
        fi.own[std::size_t(t)] = m;
        fi.rel[std::size_t(t)] = k;
        k += kPop4[m];
      }
      group_faces[std::size_t(g)] = k;
    }
  }, 1);
  std::int64_t F = 0;
  for (std::int64_t g = 0; g < n_groups; ++g) {
    fi.base[std::size_t(g)] = F;
    F += group_faces[std::size_t(g)];
  }
  if (F != out.F)
    throw std::runtime_error("_kernel: counted " + std::to_string(F) + " triangles, " +
                             std::to_string(out.F) + " from the hull facets");
  out.serial_tables += now() - serial0;
  out.tri_v = Buf<I>(std::size_t(F), 3);
  out.tri_t = Buf<I>(std::size_t(F), 2);
  out.tri_o = Buf<I>(std::size_t(F), 2);
  out.tri_hull = Buf<bool>(std::size_t(F), 0);
  out.tri_att = Buf<bool>(std::size_t(F), 0);
  out.tri_rho = Buf<double>(std::size_t(F), 0);
  out.tri_mu = Buf<double>(std::size_t(F), 0);
  out.tri_Mu = Buf<double>(std::size_t(F), 0);
  I* const TV0 = out.tri_v.data();
  I* const TT0 = out.tri_t.data();
  I* const TO0 = out.tri_o.data();
  bool* const TH0 = out.tri_hull.data();
  bool* const TA0 = out.tri_att.data();
  double* const TR0 = out.tri_rho.data();
  double* const Tmu0 = out.tri_mu.data();
  double* const TMu0 = out.tri_Mu.data();
  std::int64_t n_exact_total = 0;
  for_range(T, par, [&](std::int64_t b, std::int64_t e) {
    // Local copies: the bool stores below may alias anything, so pointers read through the
    // closure would be reloaded after each of them.
    I *const TV = TV0, *const TT = TT0, *const TO = TO0;
    bool *const TH = TH0, *const TA = TA0;
    double *const TR = TR0, *const Tmu = Tmu0, *const TMu = TMu0;
    const double* const P = P0;
    const std::int64_t* const perm = perm0;
    const std::uint8_t* const C = C0;
    const I* const V = V0;
    const I* const N = N0;
    const double* const R = R0;
    std::int64_t n_exact = 0;
    RadiusStats rst;
    for (std::int64_t t = b; t < e; ++t) {
      const std::uint8_t m = fi.own[std::size_t(t)];
      std::int64_t k = fi.first(t);
      const I* v = V + 4 * t;
      if (t + 2 < e)  // the rows of the neighbours two tets ahead (they may be far in memory)
        for (int f = 0; f < 4; ++f) {
          const std::int64_t nb2 = N[4 * (t + 2) + f];
          if (nb2 > t + 2) {
            __builtin_prefetch(V + 4 * nb2);
            __builtin_prefetch(N + 4 * nb2);
            __builtin_prefetch(R + nb2);
          }
        }
      for (int f = 0; f < 4; ++f) {
        if (!(m & (1u << f))) continue;
        std::int64_t rk[3] = {v[(f + 1) & 3], v[(f + 2) & 3], v[(f + 3) & 3]};
        std::int64_t idx[3] = {perm[rk[0]], perm[rk[1]], perm[rk[2]]};
        sort3(idx, rk);
        const double *pa = P + 3 * rk[0], *pb = P + 3 * rk[1], *pc = P + 3 * rk[2];
        const std::int64_t d = v[f];
        const std::int64_t nb = N[4 * t + f];
        TV[3 * k] = I(idx[0]);
        TV[3 * k + 1] = I(idx[1]);
        TV[3 * k + 2] = I(idx[2]);
        TT[2 * k] = I(t);
        TT[2 * k + 1] = I(nb);
        TO[2 * k] = I(perm[d]);
        if (!wanted(C, rk[0], rk[1], rk[2])) {  // no vertex in the core: placeholders
          TO[2 * k + 1] = nb < 0 ? I(-1) : I(perm[V[4 * nb + find4(N + 4 * nb, t)]]);
          TH[k] = nb < 0;
          TA[k] = false;
          TR[k] = Tmu[k] = TMu[k] = kNotComputed;
          ++k;
          continue;
        }
        const TriangleGeometry geom(pa, pb, pc);
        bool att = geom.attached(P + 3 * d, n_exact);
        double mu;
        if (nb < 0) {
          TO[2 * k + 1] = -1;
          TH[k] = true;
          mu = Tmu[k] = TMu[k] = R[t];
        } else {
          const int g = find4(N + 4 * nb, t);
          const std::int64_t d2 = V[4 * nb + g];
          TO[2 * k + 1] = I(perm[d2]);
          TH[k] = false;
          mu = Tmu[k] = std::min(R[t], R[nb]);
          TMu[k] = std::max(R[t], R[nb]);
          if (!att) att = geom.attached(P + 3 * d2, n_exact);
        }
        TA[k] = att;
        // rho <= mu holds exactly (every circumsphere of a tet through the triangle contains
        // its circle); rounding can break it by an ulp (cospherical points): clamp, as the
        // numpy core does, so a triangle never enters the complex after its tetrahedron.
        TR[k] = std::min(geom.circumradius(rst), mu);
        ++k;
      }
    }
    __atomic_fetch_add(&n_exact_total, n_exact, __ATOMIC_RELAXED);
    __atomic_fetch_add(&out.tri_radius.extended, rst.extended, __ATOMIC_RELAXED);
    __atomic_fetch_add(&out.tri_radius.exact, rst.exact, __ATOMIC_RELAXED);
  });
  out.tri_exact = n_exact_total;
}

// The edge pass on threads: blocks of T / 32 tets, from 16,384 to 65,536 (smaller blocks
// balance the threads, larger ones walk fewer rings twice), 16 blocks per wave.
constexpr std::int64_t kEdgeBlockMin = 16384, kEdgeBlockMax = 65536;
constexpr std::int64_t kEdgeWave = 16;

// One edge, before its vertices are mapped to input rows.
struct EdgeRecord {
  std::int64_t a, b;  // ranks
  double rho, mu, Mu;
  bool hull, att;
};

// The edges owned by tets [lo, hi): an edge is owned by the lowest-id tet of its ring (and
// there by its local index), and emitted in (owner, local index) order, the order of one
// sequential scan of all tets.  Each tet of the range starts a walk around each of its 6
// local edges not yet marked; a walk marks the edge in every tet of its ring inside the range
// (a block's marks are its own: no other block reads or writes them), and emits the edge when
// its owner lies in the range.  A ring that spans blocks is walked once per block (about 7%
// more walks at blocks of 65,536 tets, 12% at 16,384); its edge is emitted by one block only.
template <class I, class Emit>
void edge_block(const Work& w, const Tables<I>& out, const FaceIndex& fi, std::uint8_t* mark,
                std::int64_t lo, std::int64_t hi, std::int64_t& n_exact_out, Emit&& emit) {
  // Everything the walk reads, as local values: the mark stores (bytes) may alias anything,
  // so values reached through references or a closure would be reloaded after each of them.
  const double* const P = w.Pl.data();
  const I* const V = out.tet_v.data();
  const I* const N = out.tet_n.data();
  const double* const R = out.tet_rho.data();
  const bool* const TA = out.tri_att.data();
  const double* const TR = out.tri_rho.data();
  const std::uint8_t* const own = fi.own.data();
  const std::uint32_t* const rel = fi.rel.data();
  const std::int64_t* const base = fi.base.data();
  const std::uint8_t* const C = w.core_or_null();
  const double inf = std::numeric_limits<double>::infinity();
  std::int64_t n_exact = 0;
  auto set = [mark](std::int64_t t, int e) { mark[t] = std::uint8_t(mark[t] | (1u << e)); };
  // triangle id of face f of tet t when t owns it
  auto tri_id = [own, rel, base](std::int64_t t, int f) -> std::int64_t {
    return base[std::size_t(t >> FaceIndex::kGroupBits)] + std::int64_t(rel[std::size_t(t)]) +
           kPop4[own[std::size_t(t)] & ((1u << f) - 1u)];
  };
  for (std::int64_t t0 = lo; t0 < hi; ++t0) {
    for (int e0 = 0; e0 < 6; ++e0) {
      if (mark[t0] & (1u << e0)) continue;
      set(t0, e0);
      const int i = kEdgeEnds[e0][0], j = kEdgeEnds[e0][1];
      const std::int64_t a = V[4 * t0 + i], b = V[4 * t0 + j];
      const double *pa = P + 3 * a, *pb = P + 3 * b;
      int kk = -1, ll = -1;  // the two other local indices
      for (int s = 0; s < 4; ++s)
        if (s != i && s != j) (kk < 0 ? kk : ll) = s;
      // an edge without a vertex in the core: the walk only marks its ring and finds its
      // owner (no predicates, no radii); its values are placeholders
      const bool full = wanted(C, a, b);
      double Mu = R[t0], mu = inf;
      bool att = false;
      std::int64_t tmin = t0;  // the lowest-id tet of the ring (the edge's owner)
      // Walk around the edge: cross face `ck` of `cur`, the triangle (a, b, x), x = local
      // `cl` of cur.  Returns true when the walk comes back to t0 (interior edge), false at
      // the hull.  The triangle's id: the lower-id tet of the two owns the face.
      auto walk = [&](int ck, int cl) -> bool {
        double lmu = mu, lMu = Mu;
        bool latt = att;
        std::int64_t ltmin = tmin, lexact = 0;
        std::int64_t cur = t0, x = V[4 * cur + cl];
        bool closed;
        for (;;) {
          const std::int64_t nxt = N[4 * cur + ck];
          if (nxt >= 0) {  // what the step after next reads (the walk is latency-bound)
            __builtin_prefetch(N + 4 * nxt);
            __builtin_prefetch(R + nxt);
            __builtin_prefetch(rel + nxt);
          }
          if (full && !latt) latt = attached_edge(pa, pb, P + 3 * x, lexact);
          if (nxt < 0) {
            if (full) {
              const std::int64_t tid = tri_id(cur, ck);
              lmu = std::min(lmu, TA[tid] ? R[cur] : TR[tid]);
            }
            closed = false;
            break;
          }
          // locals of a, b, x in nxt (each there once), and of its fourth vertex
          const I* wv = V + 4 * nxt;
          const int ia = (wv[1] == a) + 2 * (wv[2] == a) + 3 * (wv[3] == a);
          const int ib = (wv[1] == b) + 2 * (wv[2] == b) + 3 * (wv[3] == b);
          const int ix = (wv[1] == x) + 2 * (wv[2] == x) + 3 * (wv[3] == x);
          const int im = 6 - ia - ib - ix;  // opposite the face shared with cur
          if (full) {
            const std::int64_t tid = nxt > cur ? tri_id(cur, ck) : tri_id(nxt, im);
            const double rc = R[cur], rn = R[nxt];
            // low(triangle) = rho if not attached else mu (= min rho of its tets)
            lmu = std::min(lmu, TA[tid] ? std::min(rc, rn) : TR[tid]);
            lMu = std::max(lMu, rn);
          }
          if (nxt == t0) {
            closed = true;
            break;
          }
          if (nxt >= lo && nxt < hi) set(nxt, kEdgeIndex[ia][ib]);
          ltmin = std::min(ltmin, nxt);
          cur = nxt;
          ck = ix;
          x = wv[im];
        }
        mu = lmu, Mu = lMu, att = latt, tmin = ltmin;
        n_exact += lexact;
        return closed;
      };
      bool hull = false;
      if (!walk(kk, ll)) {
        hull = true;
        walk(ll, kk);
      }
      if (tmin < lo) continue;  // owned by an earlier block, which emits it
      if (!full) {
        emit(EdgeRecord{a, b, kNotComputed, kNotComputed, kNotComputed, hull, false});
        continue;
      }
      // half the length <= every incident triangle's entry, up to rounding: clamp (as above)
      emit(EdgeRecord{a, b, std::min(half_length(pa, pb), mu), mu, Mu, hull, att});
    }
  }
  n_exact_out += n_exact;
}

template <class I>
void edges_and_vertices(Work& w, Tables<I>& out, FaceIndex& fi, bool par) {
  const std::int64_t* perm = w.perm.data();
  const std::int64_t T = out.T, n = out.n;
  // Euler characteristic of a triangulated ball: n - E + F - T = 1.
  const std::int64_t E = n + out.F - T - 1;
  out.E = E;
  out.edge_v = Buf<I>(std::size_t(E), 2);
  out.edge_hull = Buf<bool>(std::size_t(E), 0);
  out.edge_att = Buf<bool>(std::size_t(E), 0);
  out.edge_rho = Buf<double>(std::size_t(E), 0);
  out.edge_mu = Buf<double>(std::size_t(E), 0);
  out.edge_Mu = Buf<double>(std::size_t(E), 0);
  I* EV = out.edge_v.data();
  bool *EH = out.edge_hull.data(), *EA = out.edge_att.data();
  double *ER = out.edge_rho.data(), *Emu = out.edge_mu.data(), *EMu = out.edge_Mu.data();
  std::vector<std::uint8_t> mark(std::size_t(T), 0);
  auto store = [&](std::int64_t k, const EdgeRecord& r) {
    EV[2 * k] = I(r.a);  // ranks until the vertex pass below
    EV[2 * k + 1] = I(r.b);
    EH[k] = r.hull;
    EA[k] = r.att;
    ER[k] = r.rho;
    Emu[k] = r.mu;
    EMu[k] = r.Mu;
  };
  std::int64_t count = 0, n_exact = 0;
  auto overflow = [&]() {
    return std::runtime_error("_kernel: more edges than Euler's formula allows (" +
                              std::to_string(E) + ")");
  };
  if (par && T >= 4 * kEdgeBlockMin) {
    // Waves of blocks on threads, each block into its own buffer; after a wave the buffers
    // are copied out in block order, so the table is the sequential one (the same rows in
    // the same order, whatever the threads did).  A wave's buffers hold ~1/8 of the edges of
    // 1e6 points at most (kEdgeWave blocks), reused from wave to wave.
    const std::int64_t block = std::clamp(T / 32, kEdgeBlockMin, kEdgeBlockMax);
    const std::int64_t n_blocks = (T + block - 1) / block;
    std::vector<std::vector<EdgeRecord>> bufs(std::size_t(std::min(n_blocks, kEdgeWave)));
    std::vector<std::int64_t> exact(bufs.size(), 0), offset(bufs.size() + 1, 0);
    for (std::int64_t w0 = 0; w0 < n_blocks; w0 += kEdgeWave) {
      const std::int64_t nw = std::min(kEdgeWave, n_blocks - w0);
      for_range(nw, true, [&](std::int64_t q0, std::int64_t q1) {
        for (std::int64_t q = q0; q < q1; ++q) {
          auto& buf = bufs[std::size_t(q)];
          buf.clear();
          const std::int64_t lo = (w0 + q) * block, hi = std::min(T, lo + block);
          exact[std::size_t(q)] = 0;
          edge_block(w, out, fi, mark.data(), lo, hi, exact[std::size_t(q)],
                     [&](const EdgeRecord& r) { buf.push_back(r); });
        }
      }, 1);
      for (std::size_t q = 0; q < std::size_t(nw); ++q) {
        offset[q + 1] = offset[q] + std::int64_t(bufs[q].size());
        n_exact += exact[q];
      }
      if (count + offset[std::size_t(nw)] > E) throw overflow();
      for_range(nw, true, [&](std::int64_t q0, std::int64_t q1) {
        for (std::int64_t q = q0; q < q1; ++q) {
          const auto& buf = bufs[std::size_t(q)];
          const std::int64_t base = count + offset[std::size_t(q)];
          for (std::size_t i = 0; i < buf.size(); ++i) store(base + std::int64_t(i), buf[i]);
        }
      }, 1);
      count += offset[std::size_t(nw)];
    }
  } else {
    edge_block(w, out, fi, mark.data(), 0, T, n_exact, [&](const EdgeRecord& r) {
      if (count >= E) throw overflow();
      store(count++, r);
    });
  }
  if (count != E)
    throw std::runtime_error("_kernel: found " + std::to_string(count) +
                             " edges, Euler's formula says " + std::to_string(E));
  out.edge_exact = n_exact;
  // not needed any more: free them before the vertex tables
  std::vector<std::uint8_t>().swap(mark);
  fi.clear();
  std::vector<double>().swap(w.Pl);

  // Vertices: reductions over their edges, in rank order, then scattered to input rows.
  double serial0 = now();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> vmu(std::size_t(n), inf), vMu(std::size_t(n), -inf);
  std::vector<std::uint8_t> vhull(std::size_t(n), 0);
  for (std::int64_t k = 0; k < E; ++k) {
    const double low = EA[k] ? Emu[k] : ER[k];
    for (int s = 0; s < 2; ++s) {
      const std::size_t u = std::size_t(EV[2 * k + s]);
      vmu[u] = std::min(vmu[u], low);
      vMu[u] = std::max(vMu[u], EMu[k]);
      vhull[u] |= std::uint8_t(EH[k]);
    }
  }
  out.serial_tables += now() - serial0;
  for_range(E, par, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t k = b; k < e; ++k) {
      const std::int64_t ia = perm[EV[2 * k]], ib = perm[EV[2 * k + 1]];
      EV[2 * k] = I(std::min(ia, ib));
      EV[2 * k + 1] = I(std::max(ia, ib));
    }
  });
  out.vert_hull = Buf<bool>(std::size_t(n), 0);
  out.vert_mu = Buf<double>(std::size_t(n), 0);
  out.vert_Mu = Buf<double>(std::size_t(n), 0);
  serial0 = now();
  const std::uint8_t* const C = w.core_or_null();
  for (std::int64_t r = 0; r < n; ++r) {
    const std::size_t u = std::size_t(perm[r]);
    const bool full = C == nullptr || C[r];
    out.vert_hull[u] = vhull[std::size_t(r)] != 0;
    out.vert_mu[u] = full ? vmu[std::size_t(r)] : kNotComputed;
    out.vert_Mu[u] = full ? vMu[std::size_t(r)] : kNotComputed;
  }
  out.serial_tables += now() - serial0;
}

// Give the freed triangulation back to the system before the big tables are allocated.
// (The parallel TDS allocates through tbbmalloc; asking an unused tbbmalloc crashes it.)
inline void release_free_memory(bool used_tbbmalloc) {
#ifdef CGAL_LINKED_WITH_TBB
  if (used_tbbmalloc) scalable_allocation_command(TBBMALLOC_CLEAN_ALL_BUFFERS, nullptr);
#endif
  (void)used_tbbmalloc;
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

struct Parallelism {
  bool triangulation, tables;
};

inline Parallelism choose_parallel(std::optional<bool> parallel, std::int64_t n) {
  if (!kHaveTbb) return {false, false};
  if (parallel.has_value()) return {*parallel, *parallel};
  return {n >= kParallelTriangulationThreshold, n >= kParallelTablesThreshold};
}

template <class I>
void table_passes(const double* P, Work& w, Tables<I>& out, bool par,
                  const Checkpoint& checkpoint) {
  const std::int64_t n = out.n;
  PhaseTimer tm = out.timer(kTetrahedra);
  if (w.Pl.empty()) {  // (made beside the insertion when the tables are threaded)
    const double serial0 = now();
    rank_coordinates(P, n, w);
    out.serial_tables += now() - serial0;
  }
  tetra_radii(w, out, par);
  tm.stop();
  checkpoint();
  tm = out.timer(kTriangles);
  FaceIndex fi;
  triangles(w, out, fi, par);
  tm.stop();
  checkpoint();
  tm = out.timer(kEdges);
  edges_and_vertices(w, out, fi, par);
  // tetra_vertices: ranks -> input rows
  I* V = out.tet_v.data();
  const std::int64_t* perm = w.perm.data();
  for_range(4 * out.T, par, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) V[i] = I(perm[V[i]]);
  });
  tm.stop();
}

// The tables of the points; index columns int32 unless a count exceeds kMaxCount32 or
// `wide` (int64 on request: the tests compare both).
// `core` (n flags, or null): compute only the simplices with a vertex in it (Work::core).
inline void compute(const double* P, std::int64_t n, Parallelism how, bool wide, AnyTables& out,
                    const Checkpoint& checkpoint, const bool* core = nullptr) {
  Stats st;
  st.n = n;
  st.parallel_triangulation = how.triangulation;
  st.parallel_tables = how.tables;
  const bool par = how.tables;
  Work w;
  // The sequential insertion beside threaded tables gets memory faulted in ahead of it by a
  // helper thread (arena.hpp; the other core is idle during the insertion); once the
  // triangulation is destroyed, the same pages go to the table passes' large buffers.
  // With kept pages (keep_pages, arena.hpp) the sequential insertion always takes its memory
  // from the kept range, reserved large enough for the tables that follow it.
  std::unique_ptr<PrefaultArena> arena;
  const bool keep = keep_pages_on();
  if (!how.triangulation && (how.tables || keep))
    arena = std::make_unique<PrefaultArena>(
        (keep ? kKeptBytesPerPoint : kArenaBytesPerPoint) * std::size_t(n),
        std::clamp<std::size_t>(kArenaAheadPerPoint * std::size_t(n), 2 << 20, 64 << 20));
  auto fill = [&](std::int64_t T, std::int64_t, const auto& cells) {
    if (wide || needs_wide(n, T, st.F, st.E))
      write_tets(out.emplace<Tables<std::int64_t>>(), cells, T, par);
    else
      write_tets(out.emplace<Tables<std::int32_t>>(), cells, T, par);
  };
#ifdef CGAL_LINKED_WITH_TBB
  if (how.triangulation)
    triangulate<ParDT>(P, n, st, w, how.tables, nullptr, checkpoint, fill);
  else
#endif
    triangulate<SeqDT>(P, n, st, w, how.tables, arena.get(), checkpoint, fill);
  release_free_memory(how.triangulation);
  if (core != nullptr) {
    w.core.resize(std::size_t(n));
    for (std::int64_t r = 0; r < n; ++r)
      w.core[std::size_t(r)] = std::uint8_t(core[w.perm[std::size_t(r)]]);
  }
  st.arena_kept = arena && arena->kept();
  RecycledPages pages(arena ? arena->take_used() : std::pair<char*, std::size_t>(),
                      st.arena_kept);
  arena.reset();
  PagesScope pages_scope(&pages);
  checkpoint();
  std::visit([&](auto& t) {
    static_cast<Stats&>(t) = st;
    table_passes(P, w, t, par, checkpoint);
  }, out);
}

}  // namespace as3d
