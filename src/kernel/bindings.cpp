// bindings.cpp -- the nanobind module `_kernel` of alphashape3d_plugins: Python entry points
// over the headers (geometry.hpp: radii and predicates; tables.hpp: the triangulation and the
// spectrum tables; locate.hpp: exact point location and membership; timing.hpp; arena.hpp:
// the insertion's memory, faulted in ahead of it).  Here only:
// argument checks, the GIL, Ctrl-C, and handing C++ buffers to numpy without copies.
//
// SPDX-License-Identifier: GPL-3.0-or-later

#include "arena.hpp"  // first: it defines CGAL_ALLOCATOR for every CGAL header below

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <CGAL/version.h>

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/version.h>
#endif

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>

#include "buffer.hpp"
#include "geometry.hpp"
#include "locate.hpp"
#include "tables.hpp"
#include "timing.hpp"

namespace nb = nanobind;
using namespace nb::literals;

namespace {

using namespace as3d;

// Hand a buffer to numpy (needs the GIL); 1-D when it has no columns.
template <class T>
using NpArray = nb::ndarray<nb::numpy, T>;

template <class T>
NpArray<T> to_numpy(Buf<T>& buf) {
  const std::size_t rows = buf.rows(), cols = buf.cols();
  T* p = buf.release();
  nb::capsule owner(p, [](void* q) noexcept { big_free(q); });
  std::size_t shape[2] = {rows, cols};
  return NpArray<T>(p, cols == 0 ? 1 : 2, shape, owner);
}

// Called from the thread that released the GIL: take it briefly, let Python run its signal
// handlers; a KeyboardInterrupt (or any exception they raise) leaves as nb::python_error,
// unwinding the computation (every buffer is RAII).
void check_signals() {
  nb::gil_scoped_acquire acquire;
  if (PyErr_CheckSignals() != 0) throw nb::python_error();
}

// ------------------------------------------------------------------------------------------
// Python entry points.

using PointsIn = nb::ndarray<const double, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using TetIn = nb::ndarray<const std::int64_t, nb::shape<-1, 4>, nb::c_contig, nb::device::cpu>;
using IdxIn = nb::ndarray<const std::int64_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

void check_finite(const double* P, std::size_t count, const char* what) {
  for (std::size_t i = 0; i < count; ++i)
    if (!std::isfinite(P[i]))
      throw std::invalid_argument(std::string(what) + ": expected finite coordinates, found " +
                                  std::to_string(P[i]) + " at flat index " + std::to_string(i));
}

template <class I>
void tables_to_dict(Tables<I>& out, nb::dict& d) {
  d["tetra_vertices"] = to_numpy(out.tet_v);
  d["tetra_neighbors"] = to_numpy(out.tet_n);
  d["tetra_rho"] = to_numpy(out.tet_rho);
  d["tetra_volume"] = to_numpy(out.tet_vol);
  d["triangle_vertices"] = to_numpy(out.tri_v);
  d["triangle_tetra"] = to_numpy(out.tri_t);
  d["triangle_opposite"] = to_numpy(out.tri_o);
  d["triangle_on_hull"] = to_numpy(out.tri_hull);
  d["triangle_attached"] = to_numpy(out.tri_att);
  d["triangle_rho"] = to_numpy(out.tri_rho);
  d["triangle_mu"] = to_numpy(out.tri_mu);
  d["triangle_Mu"] = to_numpy(out.tri_Mu);
  d["edge_vertices"] = to_numpy(out.edge_v);
  d["edge_on_hull"] = to_numpy(out.edge_hull);
  d["edge_attached"] = to_numpy(out.edge_att);
  d["edge_rho"] = to_numpy(out.edge_rho);
  d["edge_mu"] = to_numpy(out.edge_mu);
  d["edge_Mu"] = to_numpy(out.edge_Mu);
  d["vertex_on_hull"] = to_numpy(out.vert_hull);
  d["vertex_mu"] = to_numpy(out.vert_mu);
  d["vertex_Mu"] = to_numpy(out.vert_Mu);
}

using CoreIn = nb::ndarray<const bool, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

nb::dict spectrum(PointsIn points, std::optional<bool> parallel, bool timings, bool wide,
                  std::optional<CoreIn> core) {
  const std::int64_t n = std::int64_t(points.shape(0));
  if (n < 4)
    throw std::invalid_argument("points: expected at least 4 points, got " + std::to_string(n));
  if (core && std::int64_t(core->shape(0)) != n)
    throw std::invalid_argument("core: expected one flag per point (" + std::to_string(n) +
                                "), got " + std::to_string(core->shape(0)));
  const bool* C = core ? core->data() : nullptr;
  const double* P = points.data();
  const Parallelism par = choose_parallel(parallel, n);
  AnyTables tables;
  const double t0 = now(), c0 = cpu_now();
  {
    nb::gil_scoped_release release;
    check_finite(P, std::size_t(n) * 3, "points");
    compute(P, n, par, wide, tables, check_signals, C);
  }
  const double t_total = now() - t0, c_total = cpu_now() - c0;
  nb::dict d;
  std::visit([&](auto& t) { tables_to_dict(t, d); }, tables);
  const Stats& out = std::visit([](auto& t) -> const Stats& { return t; }, tables);
  if (timings) {
    nb::dict tm;
    tm["parallel"] = out.parallel_triangulation || out.parallel_tables;
    tm["parallel_triangulation"] = out.parallel_triangulation;
    tm["parallel_tables"] = out.parallel_tables;
    for (int ph = 0; ph < kPhases; ++ph) {
      tm[kPhaseNames[ph]] = out.times.wall[ph];
      tm[(std::string("cpu_") + kPhaseNames[ph]).c_str()] = out.times.cpu[ph];
      tm[(std::string("peak_rss_mib_") + kPhaseNames[ph]).c_str()] = out.times.peak[ph];
    }
    tm["serial_tables"] = out.serial_tables;
    tm["arena_mib"] = out.arena_mib;
    tm["arena_kept"] = out.arena_kept;
    tm["total"] = t_total;
    tm["cpu_total"] = c_total;
    tm["triangle_exact_calls"] = out.tri_exact;
    tm["edge_exact_calls"] = out.edge_exact;
    tm["tetra_radius_extended"] = out.tet_radius.extended;
    tm["tetra_radius_exact"] = out.tet_radius.exact;
    tm["triangle_radius_extended"] = out.tri_radius.extended;
    tm["triangle_radius_exact"] = out.tri_radius.exact;
    d["timings"] = tm;
  }
  return d;
}

// Point location and membership, for int64 and int32 tables (overloads).
template <class I>
using TetInT = nb::ndarray<const I, nb::shape<-1, 4>, nb::c_contig, nb::device::cpu>;
using StartIn = std::optional<IdxIn>;
using MaskIn = nb::ndarray<const bool, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

template <class I>
TetTables<I> tables_of(const PointsIn& points, const TetInT<I>& tv, const TetInT<I>& tn) {
  const std::int64_t T = std::int64_t(tv.shape(0));
  if (std::int64_t(tn.shape(0)) != T)
    throw std::invalid_argument("tetra_neighbors: expected " + std::to_string(T) +
                                " rows like tetra_vertices, got " + std::to_string(tn.shape(0)));
  return TetTables<I>{points.data(), std::int64_t(points.shape(0)), tv.data(), tn.data(), T};
}

void check_queries(const PointsIn& queries, const StartIn& start, std::int64_t T) {
  const std::int64_t m = std::int64_t(queries.shape(0));
  const double* Q = queries.data();
  for (std::int64_t i = 0; i < m; ++i)
    if (!(std::isfinite(Q[3 * i]) && std::isfinite(Q[3 * i + 1]) && std::isfinite(Q[3 * i + 2])))
      throw std::invalid_argument("queries: expected finite coordinates, row " +
                                  std::to_string(i) + " is not");
  if (!start) return;
  if (std::int64_t(start->shape(0)) != m)
    throw std::invalid_argument("start: expected one entry per query (" + std::to_string(m) +
                                "), got " + std::to_string(start->shape(0)));
  const std::int64_t* S = start->data();
  for (std::int64_t i = 0; i < m; ++i)
    if (S[i] < 0 || S[i] >= T)
      throw std::invalid_argument("start: entry " + std::to_string(i) + " = " +
                                  std::to_string(S[i]) + " is not a tetrahedron row in [0, " +
                                  std::to_string(T) + ")");
}

bool parallel_queries(std::optional<bool> parallel, std::int64_t m) {
  if (!kHaveTbb) return false;
  return parallel.has_value() ? *parallel : m >= kParallelTablesThreshold;
}

template <class I>
NpArray<std::int64_t> locate(PointsIn points, TetInT<I> tetra_vertices, TetInT<I> tetra_neighbors,
                  PointsIn queries, StartIn start, std::optional<bool> parallel) {
  const TetTables<I> tt = tables_of<I>(points, tetra_vertices, tetra_neighbors);
  const std::int64_t m = std::int64_t(queries.shape(0));
  check_queries(queries, start, tt.T);
  Buf<std::int64_t> cell(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    const Locator<I> L(tt);
    std::int64_t* out = cell.data();
    locate_all(L, queries.data(), m, start ? start->data() : nullptr, parallel_queries(parallel, m),
               [&](std::int64_t i, const Location& loc) { out[i] = loc.cell; });
  }
  return to_numpy(cell);
}

template <class I>
std::tuple<NpArray<std::int64_t>, NpArray<std::int8_t>, NpArray<std::int8_t>, NpArray<std::int8_t>>
locate_simplex(PointsIn points, TetInT<I> tetra_vertices, TetInT<I> tetra_neighbors,
                         PointsIn queries, std::optional<bool> parallel) {
  const TetTables<I> tt = tables_of<I>(points, tetra_vertices, tetra_neighbors);
  const std::int64_t m = std::int64_t(queries.shape(0));
  check_queries(queries, std::nullopt, tt.T);
  Buf<std::int64_t> cell(std::size_t(m), 0);
  Buf<std::int8_t> type(std::size_t(m), 0), li(std::size_t(m), 0), lj(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    const Locator<I> L(tt);
    locate_all(L, queries.data(), m, nullptr, parallel_queries(parallel, m),
               [&](std::int64_t i, const Location& loc) {
                 cell[std::size_t(i)] = loc.cell;
                 type[std::size_t(i)] = loc.type;
                 li[std::size_t(i)] = loc.li;
                 lj[std::size_t(i)] = loc.lj;
               });
  }
  return {to_numpy(cell), to_numpy(type), to_numpy(li), to_numpy(lj)};
}

template <class I>
NpArray<bool> contains(PointsIn points, TetInT<I> tetra_vertices, TetInT<I> tetra_neighbors,
                    MaskIn cell_inside, PointsIn queries, std::optional<bool> parallel) {
  const TetTables<I> tt = tables_of<I>(points, tetra_vertices, tetra_neighbors);
  const std::int64_t m = std::int64_t(queries.shape(0));
  if (std::int64_t(cell_inside.shape(0)) != tt.T)
    throw std::invalid_argument("cell_inside: expected one entry per tetrahedron (" +
                                std::to_string(tt.T) + "), got " +
                                std::to_string(cell_inside.shape(0)));
  check_queries(queries, std::nullopt, tt.T);
  Buf<bool> res(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    const bool* inside = cell_inside.data();
    // A vertex is in the solid iff some INTERIOR cell has it.
    std::vector<std::uint8_t> vin(std::size_t(tt.n), 0);
    for (std::int64_t c = 0; c < tt.T; ++c)
      if (inside[c])
        for (int s = 0; s < 4; ++s) {
          const std::int64_t v = std::int64_t(tt.TV[4 * c + s]);
          if (v < 0 || v >= tt.n)
            throw std::invalid_argument("tetra_vertices: row " + std::to_string(c) +
                                        " has a vertex outside [0, n)");
          vin[std::size_t(v)] = 1;
        }
    const Locator<I> L(tt);
    bool* out = res.data();
    locate_all(L, queries.data(), m, nullptr, parallel_queries(parallel, m),
               [&](std::int64_t i, const Location& loc) {
                 out[i] = L.any_incident(loc, inside, vin.data());
               });
  }
  return to_numpy(res);
}

// For tests: CGAL's side_of_bounded_sphere alone (no filter).  `simplices` (m, 2) or (m, 3).
NpArray<bool> exact_attached(PointsIn points,
                          nb::ndarray<const std::int64_t, nb::ndim<2>, nb::c_contig,
                                      nb::device::cpu> simplices,
                          IdxIn others, bool filtered) {
  const std::int64_t n = std::int64_t(points.shape(0));
  const std::size_t m = simplices.shape(0), k = simplices.shape(1);
  if (k != 2 && k != 3) throw std::invalid_argument("simplices: expected 2 or 3 columns");
  if (others.shape(0) != m) throw std::invalid_argument("others: expected one per simplex");
  const double* P = points.data();
  const std::int64_t* Sx = simplices.data();
  const std::int64_t* O = others.data();
  for (std::size_t i = 0; i < m * k; ++i)
    if (Sx[i] < 0 || Sx[i] >= n) throw std::invalid_argument("simplices: index out of range");
  for (std::size_t i = 0; i < m; ++i)
    if (O[i] < 0 || O[i] >= n) throw std::invalid_argument("others: index out of range");
  Buf<bool> res(m, 0);
  std::int64_t n_exact = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const double* t = P + 3 * O[i];
    const std::int64_t* s = Sx + k * i;
    if (k == 3)
      res[i] = filtered
                   ? TriangleGeometry(P + 3 * s[0], P + 3 * s[1], P + 3 * s[2]).attached(t, n_exact)
                   : exact_attached_triangle(P + 3 * s[0], P + 3 * s[1], P + 3 * s[2], t);
    else
      res[i] = filtered ? attached_edge(P + 3 * s[0], P + 3 * s[1], t, n_exact)
                        : exact_attached_edge(P + 3 * s[0], P + 3 * s[1], t);
  }
  return to_numpy(res);
}

nb::dict version() {
  nb::dict d;
  d["cgal"] = std::string(CGAL_VERSION_STR);
  d["cgal_version_nr"] = std::int64_t(CGAL_VERSION_NR);
  d["tbb"] = kHaveTbb;
#ifdef CGAL_LINKED_WITH_TBB
  d["tbb_version"] = std::string(TBB_VERSION_STRING);
#else
  d["tbb_version"] = nb::none();
#endif
  d["parallel_tables_threshold"] = kParallelTablesThreshold;
  d["parallel_triangulation_threshold"] =
      kParallelTriangulationThreshold == std::numeric_limits<std::int64_t>::max()
          ? nb::none()
          : nb::cast(kParallelTriangulationThreshold);
  return d;
}

}  // namespace

void register_graph(nb::module_& m);  // the graph.hpp block at the end
void register_repair(nb::module_& m);  // the manifold.hpp block at the end
void register_tile(nb::module_& m);    // the tile.hpp block at the end

NB_MODULE(_kernel, m) {
  m.doc() =
      "CGAL kernel of alphashape3d_plugins: the 3D Delaunay triangulation and the "
      "Edelsbrunner-Muecke alpha spectrum tables in one call.";
  m.def("spectrum", &spectrum, "points"_a, nb::kw_only(), "parallel"_a = nb::none(),
        "timings"_a = false, "wide"_a = false, "core"_a = nb::none(),
        R"doc(Delaunay tables and alpha intervals of the points.

Parameters
----------
points : ndarray of float64, shape (n, 3), C-contiguous
    n >= 4 finite points, free of exact duplicates, not all coplanar. The triangulation is
    decided exactly on these coordinates (pass the user's own points, not a rounded
    transform of them); radii are computed locally (on differences to a vertex of each
    simplex), so a translated cloud gets the same radii.
parallel : bool or None, keyword-only
    True: CGAL's parallel (TBB) insertion and threaded table passes; False: one thread.
    None (auto): threaded tables from ``version()["parallel_tables_threshold"]`` points,
    sequential insertion (the parallel one loses when other processes load the machine).
    The tables are the same either way (up to row order and the rounding of radii
    computed from another first vertex). Ignored when built without TBB.
timings : bool, keyword-only
    Add a ``"timings"`` dict (seconds per phase, exact-predicate fallbacks, and
    ``arena_mib``: MiB of the sequential insertion's blocks taken from memory faulted in
    ahead of it, 0 without threaded tables or kept pages; ``arena_kept``: whether that
    memory was the range kept by ``keep_pages``).
wide : bool, keyword-only
    int64 index columns even where int32 would do (the tests compare both).
core : ndarray of bool, shape (n,), C-contiguous, optional, keyword-only
    Compute only the simplices with a vertex in ``core`` (a tile's core, for
    ``alphashape3d_plugins.tiled``): their rows are the same bits as without it. Every other
    row is still there (vertices, ``triangle_tetra``, ``triangle_opposite``, ``*_on_hull``,
    ``tetra_neighbors`` as without it), with ``rho``, ``mu``, ``Mu`` = inf, ``attached``
    False and ``tetra_volume`` 0; the vertices outside ``core`` get ``mu`` = ``Mu`` = inf.

Returns
-------
dict of ndarray
    Index columns (``tetra_vertices``, ``tetra_neighbors``, ``triangle_vertices``,
    ``triangle_tetra``, ``triangle_opposite``, ``edge_vertices``) are int32 when every count
    (n, T, F, E) is at most 2**31 - 1 and ``wide`` is False, else int64 (all the same dtype).
    ``tetra_vertices`` (T, 4) positively oriented, ``tetra_neighbors`` (T, 4)
    (face opposite vertex i, -1 on the hull), ``tetra_rho`` (T,), ``tetra_volume`` (T,)
    (``|det(p1 - p0, p2 - p0, p3 - p0)| / 6`` in double from the cell's local coordinates); ``triangle_vertices``
    (F, 3) sorted rows, ``triangle_tetra`` (F, 2), ``triangle_opposite`` (F, 2) (-1 on the
    hull), ``triangle_on_hull``, ``triangle_attached`` (F,) bool, ``triangle_rho``,
    ``triangle_mu``, ``triangle_Mu`` (F,); ``edge_vertices`` (E, 2) sorted rows,
    ``edge_on_hull``, ``edge_attached``, ``edge_rho``, ``edge_mu``, ``edge_Mu`` (E,);
    ``vertex_on_hull``, ``vertex_mu``, ``vertex_Mu`` (n,). rho: circumradius (edges: half
    length); mu, Mu: the ends of the interval where the simplex is on the boundary.
    Indices are rows of ``points``. The arrays own C++ buffers (no copies).

Notes
-----
Releases the GIL while it works; checks for signals (Ctrl-C) about every 0.2 s of the
insertion and between the table passes (raising KeyboardInterrupt). Radii in double from
coordinates local to the simplex (slivers and needles again in long double or exactly); ``attached`` decided exactly
(CGAL's side_of_bounded_sphere behind a floating-point filter).

Raises
------
ValueError
    Fewer than 4 points, non-finite coordinates, duplicates, or all points coplanar.
)doc");
  m.def("keep_pages", &set_keep_pages, "on"_a,
        R"doc(Keep the memory of one call's triangulation and tables for the next call.

Off by default. When on, a ``spectrum`` call takes its insertion's memory and then its large
table buffers from one range that stays mapped, faulted in, after the call, for the next
call (the sequential insertion then always uses it, with or without threaded tables). A
process that computes one spectrum after another (a worker of
``alphashape3d_plugins.tiled``, one tile after the other) then neither faults in nor zeroes
fresh pages each time. The range is lent to one call at a time and is free again when that
call's arrays are all freed; a call that finds it held uses fresh memory as when off.

Parameters
----------
on : bool
    Keep (True) or not (False: the range is unmapped once no call and no array holds it).

Returns
-------
bool
    The previous setting.

Notes
-----
The kept range stays in the process's resident set between calls: about the largest call's
peak (1.3 kB per point of int32 tables, 2.2 kB with int64), reserved up to 3 kB per point as
address space (``MAP_NORESERVE``).
)doc");
  m.def("locate", &locate<std::int64_t>, "points"_a, "tetra_vertices"_a, "tetra_neighbors"_a,
        "queries"_a, "start"_a = nb::none(), nb::kw_only(), "parallel"_a = nb::none(),
        R"doc(Row of a tetrahedron containing each query (closed cells), -1 outside the hull.

A visibility walk with CGAL's exact orientation predicate. Without ``start`` the queries are
sorted along a Morton curve and each walk starts from the previous query's cell (blocks of
that order on TBB threads); with ``start`` (m,) int64, query i walks from ``start[i]``.

Parameters
----------
points : ndarray of float64, shape (n, 3), C-contiguous
    The coordinates the tables index (rows of ``tetra_vertices``).
tetra_vertices, tetra_neighbors : ndarray of int64 or int32, shape (T, 4), C-contiguous
    Positively oriented cells and their neighbours (face opposite vertex i, -1 on the hull),
    as ``spectrum`` returns them (one dtype for both).
queries : ndarray of float64, shape (m, 3), C-contiguous
start : ndarray of int64, shape (m,), optional
parallel : bool or None, keyword-only
    None: threads from ``version()["parallel_tables_threshold"]`` queries.

Returns
-------
ndarray of int64, shape (m,)
    A query on a face, edge or vertex gets one of the cells around it.

Notes
-----
Releases the GIL; reads the inputs in place. Queries outside the points' bounding box are
outside without a walk. On tables that are not a Delaunay triangulation a walk that does
not end within T steps falls back to testing every cell.

Raises
------
ValueError
    Mismatched lengths, a start outside [0, T), non-finite queries, or tables that are not
    consistent (a vertex or neighbour index out of range).
)doc");
  m.def("locate", &locate<std::int32_t>, "points"_a, "tetra_vertices"_a, "tetra_neighbors"_a,
        "queries"_a, "start"_a = nb::none(), nb::kw_only(), "parallel"_a = nb::none());
  m.def("locate_simplex", &locate_simplex<std::int64_t>, "points"_a, "tetra_vertices"_a,
        "tetra_neighbors"_a, "queries"_a, nb::kw_only(), "parallel"_a = nb::none(),
        R"doc(Where each query lies, as CGAL's ``locate``: (cell, type, li, lj).

``cell`` (m,) int64: a cell containing the query, -1 outside the hull; ``type`` (m,) int8:
0 VERTEX, 1 EDGE, 2 FACET, 3 CELL, 4 OUTSIDE_CONVEX_HULL (CGAL's Locate_type numbering);
``li``, ``lj`` (m,) int8: local vertex indices in ``cell`` (vertex: li; edge: li, lj;
facet: li = the vertex opposite the facet; -1 otherwise). Arguments as ``locate``.
)doc");
  m.def("locate_simplex", &locate_simplex<std::int32_t>, "points"_a, "tetra_vertices"_a,
        "tetra_neighbors"_a, "queries"_a, nb::kw_only(), "parallel"_a = nb::none());
  m.def("contains", &contains<std::int64_t>, "points"_a, "tetra_vertices"_a,
        "tetra_neighbors"_a, "cell_inside"_a, "queries"_a, nb::kw_only(),
        "parallel"_a = nb::none(),
        R"doc(Exact membership in the closed union of the cells where ``cell_inside`` is True.

``cell_inside`` (T,) bool, C-contiguous (e.g. ``state == INTERIOR`` at one alpha); other
arguments as ``locate``. A query on a face, edge or vertex of the solid is inside: the query
is located exactly (``locate_simplex``) and is inside iff some cell incident to its simplex is
marked (the two cells of a facet, the ring of cells around an edge, every cell of a vertex).
Returns (m,) bool. Releases the GIL; reads the inputs in place.

Raises
------
ValueError
    Mismatched lengths, non-finite queries, or inconsistent tables.
)doc");
  m.def("contains", &contains<std::int32_t>, "points"_a, "tetra_vertices"_a,
        "tetra_neighbors"_a, "cell_inside"_a, "queries"_a, nb::kw_only(),
        "parallel"_a = nb::none());
  m.def("_attached", &exact_attached, "points"_a, "simplices"_a, "others"_a, nb::kw_only(),
        "filtered"_a = false,
        "For tests: is others[i] strictly inside the smallest circumsphere of simplices[i] "
        "(CGAL side_of_bounded_sphere; filtered=True uses the kernel's filter first).");
  m.def("version", &version,
        "dict: CGAL version, whether TBB is used, and the thresholds of parallel=None.");
  register_graph(m);
  register_repair(m);
  register_tile(m);
}

// ---- graph.hpp: connected components (label_components) ------------------------------------
// (kept in one block at the end of the file; see graph.hpp)
#include "classify.hpp"
#include "graph.hpp"

namespace {

// The graph functions' node counts: at least `lo`, and int32 node ids.
void check_node_count(std::int64_t n, std::int64_t lo, const char* name) {
  if (n < lo)
    throw std::invalid_argument(std::string(name) + " must be >= " + std::to_string(lo));
  if (n >= std::int64_t(std::numeric_limits<std::int32_t>::max()))
    throw std::invalid_argument(std::string(name) + " must be below 2**31 - 1");
}

template <class I>
using LinksIn = nb::ndarray<const I, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

template <class I>
nb::tuple label_components_py(std::int64_t n_nodes, LinksIn<I> a, LinksIn<I> b, bool roots) {
  check_node_count(n_nodes, 0, "n_nodes");
  if (a.shape(0) != b.shape(0)) throw std::invalid_argument("a and b: different lengths");
  const std::int64_t m = std::int64_t(a.shape(0));
  Buf<std::int32_t> parent(std::size_t(n_nodes), 0), label(std::size_t(n_nodes), 0);
  Buf<std::int32_t> root(roots ? std::size_t(n_nodes) : 0, 0);
  std::int64_t count;
  {
    nb::gil_scoped_release release;
    count = as3d::label_components<I, std::int32_t>(n_nodes, a.data(), b.data(), m,
                                                    parent.data(), label.data(),
                                                    roots ? root.data() : nullptr);
  }
  if (roots) return nb::make_tuple(count, to_numpy(label), to_numpy(root));
  return nb::make_tuple(count, to_numpy(label), nb::none());
}

template <class I>
using EndsIn = nb::ndarray<const I, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using ColumnIn = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using FlagsIn = nb::ndarray<const bool, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

template <class I>
nb::tuple label_complex_py(std::int64_t n_nodes, EndsIn<I> ends, ColumnIn rho, ColumnIn mu,
                           FlagsIn attached, double alpha, bool complement, bool roots) {
  check_node_count(n_nodes, 1, "n_nodes");
  const std::int64_t m = std::int64_t(ends.shape(0));
  if (std::int64_t(rho.shape(0)) != m || std::int64_t(mu.shape(0)) != m ||
      std::int64_t(attached.shape(0)) != m)
    throw std::invalid_argument("ends, rho, mu and attached: different lengths");
  Buf<std::int32_t> parent(std::size_t(n_nodes), 0), label(std::size_t(n_nodes), 0);
  Buf<std::int32_t> root(roots ? std::size_t(n_nodes) : 0, 0);
  std::int64_t count;
  {
    nb::gil_scoped_release release;
    count = as3d::label_complex<I, std::int32_t>(n_nodes, ends.data(), rho.data(), mu.data(),
                                                 attached.data(), m, alpha, complement,
                                                 parent.data(), label.data(),
                                                 roots ? root.data() : nullptr);
  }
  if (roots) return nb::make_tuple(count, to_numpy(label), to_numpy(root));
  return nb::make_tuple(count, to_numpy(label), nb::none());
}

template <class I>
nb::tuple weighted_forest_py(std::int64_t n_nodes, EndsIn<I> ends, ColumnIn w, bool descending) {
  check_node_count(n_nodes, 1, "n_nodes");
  const std::int64_t m = std::int64_t(ends.shape(0));
  if (std::int64_t(w.shape(0)) != m) throw std::invalid_argument("ends and w: different lengths");
  const std::size_t room = std::size_t(std::min<std::int64_t>(m, n_nodes - 1));
  Buf<std::int32_t> parent(std::size_t(n_nodes), 0), fa(room, 0), fb(room, 0);
  Buf<double> fw(room, 0);
  std::int64_t k;
  {
    nb::gil_scoped_release release;
    k = as3d::weighted_forest<I, std::int32_t>(n_nodes, ends.data(), w.data(), m, descending,
                                               parent.data(), fw.data(), fa.data(), fb.data());
  }
  fw.truncate(std::size_t(k));
  fa.truncate(std::size_t(k));
  fb.truncate(std::size_t(k));
  return nb::make_tuple(to_numpy(fw), to_numpy(fa), to_numpy(fb));
}

template <class I>
nb::tuple solid_forest_py(std::int64_t n_cells, EndsIn<I> tt, ColumnIn rho, double floor) {
  check_node_count(n_cells, 1, "n_cells");
  if (std::int64_t(rho.shape(0)) != n_cells)
    throw std::invalid_argument("rho must have one value per cell");
  const std::int64_t m = std::int64_t(tt.shape(0));
  Buf<std::int32_t> parent(std::size_t(n_cells), 0);
  std::vector<double> forest;
  std::int64_t count;
  {
    nb::gil_scoped_release release;
    count = as3d::solid_forest<I, std::int32_t>(n_cells, tt.data(), rho.data(), m, floor,
                                                parent.data(), forest);
  }
  Buf<double> out(forest.size(), 0);
  std::copy(forest.begin(), forest.end(), out.data());
  return nb::make_tuple(count, to_numpy(out));
}

template <class I>
using CellsIn = nb::ndarray<const I, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

template <class I>
NpArray<double> min_per_node_py(std::int64_t n_nodes, CellsIn<I> cells, ColumnIn values) {
  if (n_nodes < 0) throw std::invalid_argument("n_nodes must be >= 0");
  const std::int64_t rows = std::int64_t(cells.shape(0));
  if (std::int64_t(values.shape(0)) != rows)
    throw std::invalid_argument("cells and values: different lengths");
  Buf<double> out(std::size_t(n_nodes), 0);
  {
    nb::gil_scoped_release release;
    as3d::min_per_node<I>(n_nodes, cells.data(), rows, int(cells.shape(1)), values.data(),
                          out.data());
  }
  return to_numpy(out);
}

NpArray<std::uint8_t> classify_faces_py(FlagsIn on_hull, FlagsIn attached, ColumnIn rho,
                                        ColumnIn mu, ColumnIn Mu, double alpha) {
  const std::int64_t m = std::int64_t(rho.shape(0));
  if (std::int64_t(on_hull.shape(0)) != m || std::int64_t(attached.shape(0)) != m ||
      std::int64_t(mu.shape(0)) != m || std::int64_t(Mu.shape(0)) != m)
    throw std::invalid_argument("on_hull, attached, rho, mu and Mu: different lengths");
  Buf<std::uint8_t> state(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    as3d::classify_faces(on_hull.data(), attached.data(), rho.data(), mu.data(), Mu.data(), m,
                         alpha, state.data());
  }
  return to_numpy(state);
}

template <class I>
NpArray<std::int64_t> edge_order_py(std::int64_t n_vertices, LinksIn<I> src, LinksIn<I> dst) {
  if (n_vertices < 0) throw std::invalid_argument("n_vertices must be >= 0");
  if (src.shape(0) != dst.shape(0)) throw std::invalid_argument("src and dst: different lengths");
  const std::int64_t m = std::int64_t(src.shape(0));
  Buf<std::int64_t> start(std::size_t(n_vertices) + 1, 0), order(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    as3d::edge_order<I>(n_vertices, src.data(), dst.data(), m, start.data(), order.data());
  }
  return to_numpy(order);
}

using WeightsIn = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

NpArray<std::int64_t> argsort_weights_py(WeightsIn w, bool descending) {
  const std::int64_t m = std::int64_t(w.shape(0));
  Buf<std::int64_t> order(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    if (m < (std::int64_t(1) << 32))
      as3d::argsort_weights<std::uint32_t>(w.data(), m, descending, order.data());
    else
      as3d::argsort_weights<std::int64_t>(w.data(), m, descending, order.data());
  }
  return to_numpy(order);
}

}  // namespace

// Registered from the module init above (a second NB_MODULE is not allowed): see
// register_graph() at the end of NB_MODULE.
void register_graph(nb::module_& m) {
  const char* doc = R"doc(Connected components of the undirected graph on ``n_nodes`` nodes
with links ``a[i] -- b[i]`` (1-D, C-contiguous, both int32 or both int64), by union-find.

Returns ``(count, labels, roots)``: labels (n_nodes,) int32, the components ranked by their
smallest node (the labels of ``scipy.sparse.csgraph.connected_components``); roots (n_nodes,)
int32, the smallest node of each node's component, when ``roots=True``, else None. Releases
the GIL.

Raises
------
ValueError
    A link with an end outside [0, n_nodes), mismatched lengths, n_nodes >= 2**31 - 1.
)doc";
  m.def("label_components", &label_components_py<std::int64_t>, "n_nodes"_a, "a"_a, "b"_a,
        nb::kw_only(), "roots"_a = false, doc);
  m.def("label_components", &label_components_py<std::int32_t>, "n_nodes"_a, "a"_a, "b"_a,
        nb::kw_only(), "roots"_a = false);
  m.def("edge_order", &edge_order_py<std::int64_t>, "n_vertices"_a, "src"_a, "dst"_a,
        R"doc(The half-edges ``src[h] -> dst[h]`` grouped by undirected edge: the permutation
that sorts the keys ``(min(src, dst), max(src, dst))`` stably, i.e. numpy's
``argsort(min * n_vertices + max, kind="stable")``, by a counting sort (int64, (m,)).
Releases the GIL.

Raises
------
ValueError
    A vertex outside [0, n_vertices), mismatched lengths.
)doc");
  m.def("edge_order", &edge_order_py<std::int32_t>, "n_vertices"_a, "src"_a, "dst"_a);
  const char* doc_complex = R"doc(Connected components of the links ``ends[i, 0] -- ends[i, 1]``
((m, 2), C-contiguous, int32 or int64) of the simplices in the alpha-complex at ``alpha``
(``mu < alpha``, or ``rho < alpha`` when not ``attached``), or of those not in it when
``complement=True``; an end of -1 is node ``n_nodes - 1``. One pass over the tables, no mask
and no copy of the links. Returns ``(count, labels, roots)`` as ``label_components``. Releases
the GIL.

Raises
------
ValueError
    A link end outside [-1, n_nodes), mismatched lengths, n_nodes < 1 or >= 2**31 - 1.
)doc";
  m.def("label_complex", &label_complex_py<std::int64_t>, "n_nodes"_a, "ends"_a, "rho"_a,
        "mu"_a, "attached"_a, "alpha"_a, nb::kw_only(), "complement"_a = false,
        "roots"_a = false, doc_complex);
  m.def("label_complex", &label_complex_py<std::int32_t>, "n_nodes"_a, "ends"_a, "rho"_a,
        "mu"_a, "attached"_a, "alpha"_a, nb::kw_only(), "complement"_a = false,
        "roots"_a = false);
  const char* doc_wforest = R"doc(Kruskal's minimum spanning forest (maximum with
``descending=True``) of the links ``ends[i, 0] -- ends[i, 1]`` ((m, 2), C-contiguous, int32 or
int64; an end of -1 is node ``n_nodes - 1``; parallel links allowed) with float64 weights
``w``: the links are sorted with their ends by a radix sort and taken in the order of numpy's
``argsort(w, kind="stable")`` (of ``-w`` when descending). Returns ``(weights, a, b)`` of the
forest's links in the order taken (float64, int32, int32; a weight -0.0 comes back as 0.0).
Releases the GIL.

Raises
------
ValueError
    A link end outside [-1, n_nodes), mismatched lengths, n_nodes < 1 or >= 2**31 - 1.
)doc";
  m.def("weighted_forest", &weighted_forest_py<std::int64_t>, "n_nodes"_a, "ends"_a, "w"_a,
        nb::kw_only(), "descending"_a = false, doc_wforest);
  m.def("weighted_forest", &weighted_forest_py<std::int32_t>, "n_nodes"_a, "ends"_a, "w"_a,
        nb::kw_only(), "descending"_a = false);
  const char* doc_solid = R"doc(The solid graph of the cells: the cells ``tt[i, 0]`` and
``tt[i, 1]`` of every triangle ((F, 2), C-contiguous, int32 or int64; -1 on the hull: no link)
linked with weight ``max(rho[a], rho[b])``. The links up to ``floor`` are contracted, then a
minimum spanning forest (Kruskal) of the rest. Returns ``(count, weights)``: the components
after the contraction (every cell a node) and the forest's weights, ascending (float64).
Releases the GIL.

Raises
------
ValueError
    A cell outside [0, n_cells), len(rho) != n_cells, n_cells < 1 or >= 2**31 - 1.
)doc";
  m.def("solid_forest", &solid_forest_py<std::int64_t>, "n_cells"_a, "tt"_a, "rho"_a, "floor"_a,
        doc_solid);
  m.def("solid_forest", &solid_forest_py<std::int32_t>, "n_cells"_a, "tt"_a, "rho"_a,
        "floor"_a);
  const char* doc_min = R"doc(Per node, the smallest ``values[r]`` over the rows ``cells[r, :]``
((rows, k), C-contiguous, int32 or int64) that hold it; inf for a node in no row (float64,
(n_nodes,)). Releases the GIL.

Raises
------
ValueError
    A node outside [0, n_nodes), mismatched lengths.
)doc";
  m.def("min_per_node", &min_per_node_py<std::int64_t>, "n_nodes"_a, "cells"_a, "values"_a,
        doc_min);
  m.def("min_per_node", &min_per_node_py<std::int32_t>, "n_nodes"_a, "cells"_a, "values"_a);
  m.def("classify_faces", &classify_faces_py, "on_hull"_a, "attached"_a, "rho"_a, "mu"_a,
        "Mu"_a, "alpha"_a,
        R"doc(States of triangles or edges at ``alpha`` (uint8, (m,)) in one pass: tables.py's
``classify_faces`` (1-D C-contiguous columns; bool flags, float64 interval ends). Releases the
GIL.
)doc");
  m.def("argsort_weights", &argsort_weights_py, "w"_a, nb::kw_only(), "descending"_a = false,
        R"doc(The stable argsort of the float64 weights ``w`` (1-D, C-contiguous), ascending, or
descending when ``descending=True``: exactly numpy's ``argsort(w, kind="stable")`` (or of
``-w``), -0.0 equal to 0.0 and NaNs last in input order, by a radix sort of the weights' bits
(int64, (m,)). Releases the GIL.
)doc");
}
// ---- end of the graph.hpp block --------------------------------------------------------------

// ---- manifold.hpp: the manifold repair and the outward faces of a mesh() ---------------------
// (kept in one block at the end of the file; see manifold.hpp)
#include <utility>
#include <vector>

#include "manifold.hpp"

namespace {

template <class T, std::int64_t... S>
using In = nb::ndarray<const T, nb::shape<S...>, nb::c_contig, nb::device::cpu>;

// Hand a vector to numpy without a copy (the array owns the moved vector).
NpArray<std::int64_t> vector_to_numpy(std::vector<std::int64_t>& v) {
  auto* owned = new std::vector<std::int64_t>(std::move(v));
  if (owned->empty()) owned->reserve(1);  // a valid pointer for an empty array
  nb::capsule owner(owned, [](void* p) noexcept {
    delete static_cast<std::vector<std::int64_t>*>(p);
  });
  std::size_t shape[1] = {owned->size()};
  return NpArray<std::int64_t>(owned->data(), 1, shape, owner);
}

template <class I, class J>
void check_repair_tables(const In<J, -1, 3>& faces, const In<J, -1>& face_cell,
                         const In<I, -1, 4>& cells, const In<I, -1, 4>& neighbors,
                         const In<bool, -1>& solid) {
  if (face_cell.shape(0) != faces.shape(0))
    throw std::invalid_argument("faces and face_cell: different lengths");
  if (neighbors.shape(0) != cells.shape(0) || solid.shape(0) != cells.shape(0))
    throw std::invalid_argument("cells, neighbors and solid: different lengths");
}

// calloc'ed int32 buffer (lazily zeroed pages), handed to numpy by to_numpy_zeroed.
struct Zeroed32 {
  std::int32_t* p;
  std::size_t n;
  explicit Zeroed32(std::size_t n_)
      : p(static_cast<std::int32_t*>(std::calloc(n_ ? n_ : 1, sizeof(std::int32_t)))), n(n_) {
    if (!p) throw std::bad_alloc();
  }
  Zeroed32(const Zeroed32&) = delete;
  Zeroed32& operator=(const Zeroed32&) = delete;
  ~Zeroed32() { std::free(p); }
  NpArray<std::int32_t> to_numpy() {
    std::int32_t* q = p;
    p = nullptr;
    nb::capsule owner(q, [](void* r) noexcept { std::free(r); });
    std::size_t shape[1] = {n};
    return NpArray<std::int32_t>(q, 1, shape, owner);
  }
};

template <class I, class J>
nb::tuple manifold_pairs_py(In<J, -1, 3> faces, In<J, -1> face_cell, In<I, -1, 4> cells,
                            In<I, -1, 4> neighbors, In<bool, -1> solid) {
  check_repair_tables(faces, face_cell, cells, neighbors, solid);
  const std::int64_t nf = std::int64_t(faces.shape(0)), nt = std::int64_t(cells.shape(0));
  Buf<std::int64_t> twin(std::size_t(3 * nf), 0), lab(std::size_t(3 * nf), 0);
  Buf<std::int8_t> local(std::size_t(nf), 0);
  Zeroed32 map(std::size_t(4 * nt));
  std::vector<std::int64_t> group_h, group_id, crowded;
  std::int64_t lost = 0;
  bool have_lab;
  {
    nb::gil_scoped_release release;
    const repair::Faces<I, J> fc(faces.data(), face_cell.data(), nf, cells.data(),
                                 neighbors.data(), nt, solid.data(), local.data(), map.p, true);
    have_lab = repair::pair_half_edges(fc, twin.data(), lab.data(), group_h, group_id, crowded,
                                       lost);
  }
  nb::object lab_out = have_lab ? nb::cast(to_numpy(lab)) : nb::none();
  nb::object crowded_out = have_lab ? nb::cast(vector_to_numpy(crowded)) : nb::none();
  return nb::make_tuple(to_numpy(twin), lab_out, vector_to_numpy(group_h),
                        vector_to_numpy(group_id), crowded_out, lost, to_numpy(local),
                        map.to_numpy());
}

template <class I, class J>
nb::object manifold_repair_py(In<J, -1, 3> faces, In<J, -1> face_cell, In<I, -1, 4> cells,
                              In<I, -1, 4> neighbors, In<bool, -1> solid) {
  check_repair_tables(faces, face_cell, cells, neighbors, solid);
  const std::int64_t nf = std::int64_t(faces.shape(0)), nt = std::int64_t(cells.shape(0));
  Buf<std::int64_t> new_faces(std::size_t(nf), 3);
  std::vector<std::int64_t> vertex;
  std::int64_t rounds = 0, left = 0;
  bool ok;
  {
    nb::gil_scoped_release release;
    Buf<std::int8_t> local(std::size_t(nf), 0);
    Buf<std::int32_t> first(std::size_t(nt), 0), chain(std::size_t(nf), 0);
    const repair::Faces<I, J> fc(faces.data(), face_cell.data(), nf, cells.data(),
                                 neighbors.data(), nt, solid.data(), local.data(), first.data(),
                                 chain.data());
    ok = repair::repair_mesh(fc, new_faces.data(), vertex, rounds, left);
  }
  if (!ok) return nb::none();
  return nb::make_tuple(to_numpy(new_faces), vector_to_numpy(vertex), rounds, left);
}

template <class I, class J>
NpArray<std::int64_t> manifold_empty_twins_py(In<J, -1, 3> faces, In<J, -1> face_cell,
                                              In<I, -1, 4> cells, In<I, -1, 4> neighbors,
                                              In<bool, -1> solid, In<std::int8_t, -1> local,
                                              In<std::int32_t, -1> map,
                                              In<std::int64_t, -1> h) {
  check_repair_tables(faces, face_cell, cells, neighbors, solid);
  const std::int64_t nf = std::int64_t(faces.shape(0)), nt = std::int64_t(cells.shape(0));
  if (std::int64_t(local.shape(0)) != nf || std::int64_t(map.shape(0)) != 4 * nt)
    throw std::invalid_argument("local and map: not those of manifold_pairs on these tables");
  const std::int64_t m = std::int64_t(h.shape(0));
  Buf<std::int64_t> out(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    const std::int64_t* hp = h.data();
    for (std::int64_t i = 0; i < m; ++i)
      if (hp[i] < 0 || hp[i] >= 3 * nf) repair::out_of_range("h", i);
    const repair::Faces<I, J> fc(faces.data(), face_cell.data(), nf, cells.data(),
                                 neighbors.data(), nt, solid.data(),
                                 const_cast<std::int8_t*>(local.data()),
                                 const_cast<std::int32_t*>(map.data()), false);
    for (std::int64_t i = 0; i < m; ++i) out[std::size_t(i)] = fc.empty_twin(hp[i]);
  }
  return to_numpy(out);
}

template <class J>
nb::object manifold_number_copies_py(In<J, -1, 3> faces, In<std::int64_t, -1> lab) {
  const std::int64_t nf = std::int64_t(faces.shape(0));
  if (std::int64_t(lab.shape(0)) != 3 * nf)
    throw std::invalid_argument("lab: expected 3 entries per face");
  Buf<std::int64_t> new_faces(std::size_t(nf), 3);
  std::vector<std::int64_t> vertex;
  bool ok;
  {
    nb::gil_scoped_release release;
    ok = repair::number_copies(faces.data(), nf, lab.data(), new_faces.data(), vertex);
  }
  if (!ok) return nb::none();
  return nb::make_tuple(to_numpy(new_faces), vector_to_numpy(vertex));
}

template <class I>
nb::tuple outward_faces_py(In<std::int64_t, -1> rows, In<I, -1, 3> tri_vertices,
                           In<I, -1, 2> tri_tetra, In<I, -1, 2> tri_opposite,
                           In<I, -1, 4> cells, In<bool, -1> solid) {
  if (tri_tetra.shape(0) != tri_vertices.shape(0) ||
      tri_opposite.shape(0) != tri_vertices.shape(0))
    throw std::invalid_argument("tri_vertices, tri_tetra, tri_opposite: different lengths");
  if (solid.shape(0) != cells.shape(0))
    throw std::invalid_argument("cells and solid: different lengths");
  const std::int64_t m = std::int64_t(rows.shape(0));
  Buf<std::int64_t> faces(std::size_t(m), 3), cell(std::size_t(m), 0), opp(std::size_t(m), 0);
  {
    nb::gil_scoped_release release;
    repair::outward_faces(rows.data(), m, tri_vertices.data(), tri_tetra.data(),
                          tri_opposite.data(), std::int64_t(tri_vertices.shape(0)),
                          cells.data(), std::int64_t(cells.shape(0)), solid.data(),
                          faces.data(), cell.data(), opp.data());
  }
  return nb::make_tuple(to_numpy(faces), to_numpy(cell), to_numpy(opp));
}

template <class I, class J>
void def_repair(nb::module_& m, const char* doc_pairs, const char* doc_empty,
                const char* doc_repair) {
  if (doc_pairs) {
    m.def("manifold_pairs", &manifold_pairs_py<I, J>, "faces"_a, "face_cell"_a, "cells"_a,
          "neighbors"_a, "solid"_a, doc_pairs);
    m.def("manifold_empty_twins", &manifold_empty_twins_py<I, J>, "faces"_a, "face_cell"_a,
          "cells"_a, "neighbors"_a, "solid"_a, "local"_a, "map"_a, "h"_a, doc_empty);
    m.def("manifold_repair", &manifold_repair_py<I, J>, "faces"_a, "face_cell"_a, "cells"_a,
          "neighbors"_a, "solid"_a, doc_repair);
  } else {
    m.def("manifold_repair", &manifold_repair_py<I, J>, "faces"_a, "face_cell"_a, "cells"_a,
          "neighbors"_a, "solid"_a);
    m.def("manifold_pairs", &manifold_pairs_py<I, J>, "faces"_a, "face_cell"_a, "cells"_a,
          "neighbors"_a, "solid"_a);
    m.def("manifold_empty_twins", &manifold_empty_twins_py<I, J>, "faces"_a, "face_cell"_a,
          "cells"_a, "neighbors"_a, "solid"_a, "local"_a, "map"_a, "h"_a);
  }
}

}  // namespace

// Registered from the module init above, after register_graph().
void register_repair(nb::module_& m) {
  const char* doc_pairs = R"doc(The pairing of manifold.split_nonmanifold before its rounds.

``faces`` (F, 3) outward boundary faces and ``face_cell`` (F,) their solid cells (both int32
or both int64); ``cells``, ``neighbors`` (T, 4) (both int32 or both int64) and ``solid`` (T,)
bool; all C-contiguous. Returns ``(twin, lab, group_h, group_id, crowded, lost, local,
map)``: ``twin`` (3 F,)
int64 the partner of every half-edge ``3 f + k`` (its edge's other half-edge when the edge
has two faces, else the one across its solid wedge); ``lab`` (3 F,) int64 the smallest corner
of every corner's fan, or None when "next corner around the vertex" is not a permutation;
``group_h``, ``group_id`` int64 the half-edges of the edges of more than two faces, grouped by
edge, and the edge's rank among all edges; ``crowded`` int64 (None without ``lab``) the ranks
of those edges whose pairs still join the same two vertex copies (ascending); ``lost`` the
half-edges without a consistent partner; ``local`` (F,) int8 and ``map`` (4 T,) int32 the face map that
``manifold_empty_twins`` reads (the column of each face's cell opposite it; 4 cell + column
-> face, checked on use). The same arrays as the numpy code in manifold.py. Releases the GIL.

Raises
------
ValueError
    Mismatched lengths or an index out of range (the caller then runs the numpy code).
RuntimeError
    A walk around an edge that does not close (an inconsistent neighbour table).
)doc";
  const char* doc_empty = R"doc(manifold.empty_twins: the partner of each half-edge ``h``
((m,) int64) across its empty wedge, -1 where none; ``local`` and ``map`` as
``manifold_pairs`` returned them for these tables, other arguments as ``manifold_pairs``.
Releases the GIL.
)doc";
  const char* doc_repair = R"doc(manifold.split_nonmanifold in one pass: the pairing of
``manifold_pairs``, the repair rounds (with manifold.round_step, as the numpy rounds) and the
numbering of ``manifold_number_copies``. Arguments as ``manifold_pairs``. Returns
``(new_faces, vertex, rounds, left)``: (F, 3) int64 the faces on the vertex copies, (V,)
int64 the input vertex of each copy, the rounds run, the edges still crowded after them; or
None on a table that is not a consistent complex around every edge and vertex (a half-edge
without its reverse partner, fans that leave their vertex, walks that leave their edge): then
the passes one by one with numpy's rounds decide. Releases the GIL.

Raises
------
ValueError
    Mismatched lengths or an index out of range (the caller then runs the numpy code).
RuntimeError
    A walk around an edge that does not close (an inconsistent neighbour table).
)doc";
  def_repair<std::int64_t, std::int64_t>(m, doc_pairs, doc_empty, doc_repair);
  def_repair<std::int64_t, std::int32_t>(m, nullptr, nullptr, nullptr);
  def_repair<std::int32_t, std::int64_t>(m, nullptr, nullptr, nullptr);
  def_repair<std::int32_t, std::int32_t>(m, nullptr, nullptr, nullptr);
  m.def("manifold_number_copies", &manifold_number_copies_py<std::int64_t>, "faces"_a, "lab"_a,
        R"doc(The end of manifold.split_nonmanifold: one new vertex per fan (``lab`` (3 F,)
int64, every corner's fan root), numbered by input vertex, then by first corner. Returns
``(new_faces, vertex)``: (F, 3) int64 and (V,) int64, the input vertex of each new vertex;
None when some corner's root lies at another vertex (manifold._keep_fans_at_their_vertex
first). Releases the GIL.

Raises
------
ValueError
    ``lab`` of the wrong length or not orbit roots, a negative vertex.
)doc");
  m.def("manifold_number_copies", &manifold_number_copies_py<std::int32_t>, "faces"_a, "lab"_a);
  m.def("outward_faces", &outward_faces_py<std::int64_t>, "rows"_a, "tri_vertices"_a,
        "tri_tetra"_a, "tri_opposite"_a, "cells"_a, "solid"_a,
        R"doc(boundary.boundary_faces on an exactly oriented triangulation.

For the triangles ``rows`` ((m,) int64) of the tables ``tri_vertices`` (F, 3),
``tri_tetra``, ``tri_opposite`` (F, 2) over ``cells`` (T, 4) (one dtype, int32 or int64) with
``solid`` (T,) bool: ``(faces, face_cell, face_opposite)``, (m, 3), (m,), (m,) int64, the
triangles turned to face out of their solid cell (read off the cell's vertex order, as
orient.faces_into), the cell and its vertex opposite the triangle. Releases the GIL.

Raises
------
ValueError
    Mismatched lengths or an index out of range.
)doc");
  m.def("outward_faces", &outward_faces_py<std::int32_t>, "rows"_a, "tri_vertices"_a,
        "tri_tetra"_a, "tri_opposite"_a, "cells"_a, "solid"_a);
}
// ---- end of the manifold.hpp block -----------------------------------------------------------

// ---- tile.hpp: the triangles and edges a tile keeps (alphashape3d_plugins.tiled) ----------
#include "tile.hpp"

namespace {

template <class I, int C>
using ColsIn = nb::ndarray<const I, nb::shape<-1, C>, nb::c_contig, nb::device::cpu>;
using ValuesIn = nb::ndarray<const double, nb::shape<-1>, nb::c_contig, nb::device::cpu>;
using FlagsIn = nb::ndarray<const bool, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

// The interval columns of `t` from the arrays, all of `rows` rows.
template <class I>
void interval_columns(SimplexTable<I>& t, std::size_t rows, const FlagsIn& att,
                      const ValuesIn& rho, const ValuesIn& mu, const ValuesIn& Mu,
                      const FlagsIn& hull) {
  for (std::size_t r : {att.shape(0), rho.shape(0), mu.shape(0), Mu.shape(0), hull.shape(0)})
    if (r != rows)
      throw std::invalid_argument("interval columns: expected " + std::to_string(rows) +
                                  " rows like the vertices, got " + std::to_string(r));
  t.rows = std::int64_t(rows);
  t.att = att.data(), t.rho = rho.data(), t.mu = mu.data(), t.Mu = Mu.data();
  t.hull = hull.data();
}

template <int C, class I>
nb::tuple kept_to_python(const SimplexTable<I>& t, const FlagsIn& core, double alpha_max) {
  KeptRows<I> out;
  {
    nb::gil_scoped_release release;
    out = keep_rows<C>(t, core.data(), std::int64_t(core.shape(0)), alpha_max);
  }
  nb::object flag = nb::none();
  if (C == 3) flag = nb::cast(to_numpy(out.flag));
  return nb::make_tuple(to_numpy(out.v), flag, to_numpy(out.att), to_numpy(out.low),
                        to_numpy(out.mu), to_numpy(out.Mu), out.lowest_in_core);
}

template <class I>
nb::tuple keep_triangles_py(ColsIn<I, 3> v, ColsIn<I, 2> cell, ColsIn<I, 2> opp, FlagsIn att,
                            ValuesIn rho, ValuesIn mu, ValuesIn Mu, FlagsIn hull,
                            ColsIn<I, 4> tet_v, ValuesIn tet_rho, FlagsIn core,
                            double alpha_max) {
  const std::size_t F = v.shape(0);
  if (cell.shape(0) != F || opp.shape(0) != F)
    throw std::invalid_argument("triangle_tetra, triangle_opposite: expected " +
                                std::to_string(F) + " rows like triangle_vertices");
  if (tet_rho.shape(0) != tet_v.shape(0))
    throw std::invalid_argument("tetra_rho: expected " + std::to_string(tet_v.shape(0)) +
                                " rows like tetra_vertices, got " +
                                std::to_string(tet_rho.shape(0)));
  SimplexTable<I> t;
  interval_columns(t, F, att, rho, mu, Mu, hull);
  t.v = v.data(), t.cell = cell.data(), t.opp = opp.data();
  t.T = std::int64_t(tet_v.shape(0)), t.tet_v = tet_v.data(), t.tet_rho = tet_rho.data();
  return kept_to_python<3>(t, core, alpha_max);
}

template <class I>
nb::tuple keep_edges_py(ColsIn<I, 2> v, FlagsIn att, ValuesIn rho, ValuesIn mu, ValuesIn Mu,
                        FlagsIn hull, FlagsIn core, double alpha_max) {
  SimplexTable<I> t;
  interval_columns(t, v.shape(0), att, rho, mu, Mu, hull);
  t.v = v.data();
  return kept_to_python<2>(t, core, alpha_max);
}

}  // namespace

// Registered from the module init above, after register_repair().
void register_tile(nb::module_& m) {
  const char* doc_triangles = R"doc(The triangles a tile keeps, from a spectrum's table in one pass.

The rows whose lowest vertex is in ``core`` and whose entry value (``rho`` if not attached,
else ``mu``) is <= ``alpha_max``, in row order. Arguments: ``spectrum``'s
``triangle_vertices``, ``triangle_tetra``, ``triangle_opposite``, ``triangle_attached``,
``triangle_rho``, ``triangle_mu``, ``triangle_Mu``, ``triangle_on_hull``,
``tetra_vertices``, ``tetra_rho`` (index columns all int32 or all int64), and ``core`` (n,)
bool over the points.

Returns
-------
tuple
    ``(vertices (k, 3), flag (k,) uint8, attached (k,) bool, low, mu, Mu (k,) float64, k)``:
    flag bit 0 says the row ``(a, b, c)`` faces into its first cell (as
    ``orient.faces_into``), bit 1 that this cell's radius equals the triangle's ``mu``;
    ``low`` the entry value; ``mu`` inf above ``alpha_max``, ``Mu`` inf above it and on the
    hull. Releases the GIL.

Raises
------
ValueError
    Mismatched lengths, or a vertex or cell index out of range.
)doc";
  const char* doc_edges = R"doc(The edges a tile keeps, from a spectrum's table in one pass.

The rows with a vertex in ``core`` whose entry value is <= ``alpha_max``, in row order.
Arguments: ``spectrum``'s ``edge_vertices``, ``edge_attached``, ``edge_rho``, ``edge_mu``,
``edge_Mu``, ``edge_on_hull``, and ``core`` (n,) bool over the points. Returns ``(vertices
(k, 2), None, attached, low, mu, Mu, owned)`` as ``keep_triangles``, ``owned`` the number of
kept rows whose lowest vertex is in ``core``. Releases the GIL.
)doc";
  m.def("keep_triangles", &keep_triangles_py<std::int64_t>, "vertices"_a, "tetra"_a,
        "opposite"_a, "attached"_a, "rho"_a, "mu"_a, "Mu"_a, "on_hull"_a, "tetra_vertices"_a,
        "tetra_rho"_a, "core"_a, "alpha_max"_a, doc_triangles);
  m.def("keep_triangles", &keep_triangles_py<std::int32_t>, "vertices"_a, "tetra"_a,
        "opposite"_a, "attached"_a, "rho"_a, "mu"_a, "Mu"_a, "on_hull"_a, "tetra_vertices"_a,
        "tetra_rho"_a, "core"_a, "alpha_max"_a);
  m.def("keep_edges", &keep_edges_py<std::int64_t>, "vertices"_a, "attached"_a, "rho"_a,
        "mu"_a, "Mu"_a, "on_hull"_a, "core"_a, "alpha_max"_a, doc_edges);
  m.def("keep_edges", &keep_edges_py<std::int32_t>, "vertices"_a, "attached"_a, "rho"_a,
        "mu"_a, "Mu"_a, "on_hull"_a, "core"_a, "alpha_max"_a);
}
// ---- end of the tile.hpp block ---------------------------------------------------------------
