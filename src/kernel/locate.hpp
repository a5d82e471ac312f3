// locate.hpp -- exact point location in tetrahedron tables and alpha-shape membership.
//
// A visibility walk with CGAL's exact orientation predicate over the tables `spectrum`
// returns (vertices + neighbours, any index type): from a start cell, cross a face whose
// plane separates the cell from the query, until no face does.  The signs of the last cell's
// four tests say where the query is, as CGAL's `locate` does: inside the CELL, on a FACET
// (one zero), an EDGE (two zeros) or a VERTEX (three); OUTSIDE_CONVEX_HULL when the walk
// leaves through a hull face.  On a Delaunay triangulation the walk always terminates
// (Edelsbrunner 1990, acyclicity of the in-front relation); on other tables a step limit
// falls back to a scan of all cells, so an answer is always given.  Cells of zero volume
// (qhull's flat cells; never in CGAL's tables) contribute no point of their own: the solid is
// the closed union of the INTERIOR cells of positive volume; a walk that meets a flat cell
// where it would decide from it goes to the scan.
//
// Membership (`contains`): the solid is the closed union of the INTERIOR cells, so a query is
// inside iff some cell incident to its located simplex is INTERIOR: the cell; the two cells of
// the facet; the ring of cells around the edge (walked through the neighbours); for a vertex,
// a per-vertex flag set once from the interior cells.
//
// Speed: the queries are sorted along a Morton (Z-order) curve and each walk starts from the
// previous query's cell, so walks are a step or two; blocks of the sorted order run on TBB
// threads.  The inputs are read in place (no copies); nothing here needs the GIL.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#endif

#include "geometry.hpp"

namespace as3d {

// CGAL::Triangulation_3::Locate_type, same numbering.
enum LocateType : std::int8_t { kVertex = 0, kEdge = 1, kFacet = 2, kCell = 3, kOutside = 4 };

struct Location {
  std::int64_t cell = -1;          // a cell containing the query (closed), -1 outside the hull
  std::int8_t type = kOutside;     // LocateType
  std::int8_t li = -1, lj = -1;    // vertex: li; edge: li, lj (local vertex indices of `cell`);
                                   // facet: li = the local index of the opposite vertex
};

// The tables, read in place.  I: int32 or int64 indices.
template <class I>
struct TetTables {
  const double* P;
  std::int64_t n;
  const I* TV;
  const I* TN;
  std::int64_t T;
};

// Queries per block of the sorted order (one TBB task each).  The first walk of a block
// starts from cell 0: about T^(1/3) steps (~200 at T = 6.5e6), once per block.
constexpr std::int64_t kQueryBlock = 4096;

template <class I>
class Locator {
 public:
  explicit Locator(const TetTables<I>& t) : t_(t) {
    for (int a = 0; a < 3; ++a) lo_[a] = hi_[a] = 0;
    if (t.n > 0) {
      for (int a = 0; a < 3; ++a) lo_[a] = hi_[a] = t.P[a];
      for (std::int64_t i = 1; i < t.n; ++i)
        for (int a = 0; a < 3; ++a) {
          lo_[a] = std::min(lo_[a], t.P[3 * i + a]);
          hi_[a] = std::max(hi_[a], t.P[3 * i + a]);
        }
    }
  }

  // Throws std::invalid_argument on tables that are not consistent.
  Location locate(const double* qd, std::int64_t start) const {
    Location loc;
    // Outside the points' bounding box (exact comparisons): outside the hull.  This also
    // keeps far queries (1e155, where a squared distance overflows) away from the walk.
    for (int a = 0; a < 3; ++a)
      if (!(qd[a] >= lo_[a] && qd[a] <= hi_[a])) return loc;
    if (t_.T == 0) return loc;
    const Point q = pt(qd);
    std::int64_t c = (start >= 0 && start < t_.T) ? start : 0;
    int entered = -1;
    const std::int64_t limit = t_.T + 8;
    for (std::int64_t steps = 0; steps <= limit; ++steps) {
      Point p[4];
      load(c, p);
      int sign[4] = {1, 1, 1, 1};
      int exit_face = -1;
      const int off = int(steps & 3);  // rotate the first face tested (no cycling by order)
      for (int kk = 0; kk < 4; ++kk) {
        const int f = (kk + off) & 3;
        if (f == entered) continue;  // the query is strictly beyond the face we came through
        Point r[4] = {p[0], p[1], p[2], p[3]};
        r[f] = q;
        sign[f] = int(CGAL::orientation(r[0], r[1], r[2], r[3]));
        if (sign[f] < 0) {
          exit_face = f;
          break;
        }
      }
      if (exit_face < 0 && entered >= 0) {
        // The face we came through was skipped as "strictly beyond"; that holds when the
        // previous cell was positively oriented, not after a flat cell of qhull's tables.
        // Test it once here, so that the decision rests on four computed signs.
        Point r[4] = {p[0], p[1], p[2], p[3]};
        r[entered] = q;
        sign[entered] = int(CGAL::orientation(r[0], r[1], r[2], r[3]));
        if (sign[entered] < 0) exit_face = entered;
      }
      if (exit_face < 0) {
        const int zeros = (sign[0] == 0) + (sign[1] == 0) + (sign[2] == 0) + (sign[3] == 0);
        if (zeros == 4) break;  // in the plane of a flat cell: let the scan decide
        return classify(c, sign, zeros);
      }
      const std::int64_t nb = std::int64_t(t_.TN[4 * c + exit_face]);
      if (nb == -1) {  // beyond a hull face: outside the (convex) hull ...
        if (CGAL::orientation(p[0], p[1], p[2], p[3]) == CGAL::POSITIVE) return loc;
        break;  // ... unless the cell is flat (qhull's tables): its faces bound nothing
      }
      if (nb < 0 || nb >= t_.T) bad("tetra_neighbors", c);
      entered = find(t_.TN + 4 * nb, c);
      if (entered < 0) bad("tetra_neighbors", c);
      c = nb;
    }
    return scan(q);
  }

  // Any cell incident to the located simplex with inside[cell]; vertex_inside for vertices.
  bool any_incident(const Location& loc, const bool* inside, const std::uint8_t* vertex_inside)
      const {
    const std::int64_t c = loc.cell;
    switch (loc.type) {
      case kCell:
        return inside[c];
      case kFacet: {
        if (inside[c]) return true;
        const std::int64_t nb = std::int64_t(t_.TN[4 * c + loc.li]);
        return nb >= 0 && inside[nb];
      }
      case kEdge:
        return edge_ring_any(c, loc.li, loc.lj, inside);
      case kVertex:
        return vertex_inside[std::int64_t(t_.TV[4 * c + loc.li])] != 0;
      default:
        return false;
    }
  }

 private:
  void load(std::int64_t c, Point* p) const {
    for (int s = 0; s < 4; ++s) {
      const std::int64_t v = std::int64_t(t_.TV[4 * c + s]);
      if (v < 0 || v >= t_.n) bad("tetra_vertices", c);
      p[s] = pt(t_.P + 3 * v);
    }
  }

  [[noreturn]] static void bad(const char* what, std::int64_t row) {
    throw std::invalid_argument(std::string(what) + ": row " + std::to_string(row) +
                                " is inconsistent (an index out of range or a neighbour that "
                                "does not point back)");
  }

  static int find(const I* row, std::int64_t x) {
    for (int s = 0; s < 4; ++s)
      if (std::int64_t(row[s]) == x) return s;
    return -1;
  }

  // sign[f]: orientation with vertex f replaced by the query (>= 0 for all f here).
  static Location classify(std::int64_t c, const int* sign, int zeros) {
    Location loc;
    loc.cell = c;
    if (zeros == 0) {
      loc.type = kCell;
    } else if (zeros == 1) {
      loc.type = kFacet;
      for (int f = 0; f < 4; ++f)
        if (sign[f] == 0) loc.li = std::int8_t(f);
    } else if (zeros == 2) {  // on the edge of the two vertices whose tests are positive
      loc.type = kEdge;
      for (int f = 0; f < 4; ++f)
        if (sign[f] != 0) (loc.li < 0 ? loc.li : loc.lj) = std::int8_t(f);
    } else {  // zeros == 3: the vertex whose test is positive
      loc.type = kVertex;
      for (int f = 0; f < 4; ++f)
        if (sign[f] != 0) loc.li = std::int8_t(f);
    }
    return loc;
  }

  // The walk did not end (tables that are not a Delaunay triangulation): test every cell.
  Location scan(const Point& q) const {
    for (std::int64_t c = 0; c < t_.T; ++c) {
      Point p[4];
      load(c, p);
      if (CGAL::orientation(p[0], p[1], p[2], p[3]) != CGAL::POSITIVE) continue;
      int sign[4];
      bool in = true;
      for (int f = 0; f < 4 && in; ++f) {
        Point r[4] = {p[0], p[1], p[2], p[3]};
        r[f] = q;
        sign[f] = int(CGAL::orientation(r[0], r[1], r[2], r[3]));
        in = sign[f] >= 0;
      }
      if (in)
        return classify(c, sign, (sign[0] == 0) + (sign[1] == 0) + (sign[2] == 0) +
                                     (sign[3] == 0));
    }
    return Location{};
  }

  // Around the edge (local vertices i, j of c): the ring of cells through their neighbours,
  // both ways from c when the edge is on the hull.
  bool edge_ring_any(std::int64_t c0, int i, int j, const bool* inside) const {
    if (inside[c0]) return true;
    const std::int64_t a = std::int64_t(t_.TV[4 * c0 + i]), b = std::int64_t(t_.TV[4 * c0 + j]);
    int k = -1, l = -1;
    for (int s = 0; s < 4; ++s)
      if (s != i && s != j) (k < 0 ? k : l) = s;
    // Cross the face of `cur` opposite local `ck` (it holds a, b and x = the vertex at `cl`).
    auto walk = [&](int ck, int cl, bool& hit) -> bool {  // true: came back to c0
      std::int64_t cur = c0, x = std::int64_t(t_.TV[4 * c0 + cl]);
      for (std::int64_t steps = 0; steps <= t_.T; ++steps) {
        const std::int64_t nxt = std::int64_t(t_.TN[4 * cur + ck]);
        if (nxt < 0) return false;
        if (nxt >= t_.T) bad("tetra_neighbors", cur);
        if (nxt == c0) return true;
        if (inside[nxt]) {
          hit = true;
          return true;
        }
        const I* w = t_.TV + 4 * nxt;
        int ix = -1, im = -1;
        for (int s = 0; s < 4; ++s) {
          const std::int64_t v = std::int64_t(w[s]);
          if (v == x) ix = s;
          else if (v != a && v != b) im = s;
        }
        if (ix < 0 || im < 0) bad("tetra_neighbors", cur);
        cur = nxt;
        ck = ix;
        x = std::int64_t(w[im]);
      }
      bad("tetra_neighbors", cur);
    };
    bool hit = false;
    if (walk(k, l, hit) || hit) return hit;
    walk(l, k, hit);
    return hit;
  }

  TetTables<I> t_;
  double lo_[3], hi_[3];
};

// 63-bit Morton codes of the queries on a 2^21 grid over their bounding box (non-finite
// coordinates go to the end; the caller rejects them).
inline void morton_order(const double* Q, std::int64_t m, std::vector<std::int64_t>& order,
                         bool parallel) {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  bool any = false;
  for (std::int64_t i = 0; i < m; ++i) {
    const double* q = Q + 3 * i;
    if (!(std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]))) continue;
    for (int a = 0; a < 3; ++a) {
      lo[a] = any ? std::min(lo[a], q[a]) : q[a];
      hi[a] = any ? std::max(hi[a], q[a]) : q[a];
    }
    any = true;
  }
  double scale[3];
  for (int a = 0; a < 3; ++a) {
    const double w = hi[a] - lo[a];
    scale[a] = (w > 0 && std::isfinite(w)) ? 2097151.0 / w : 0.0;
  }
  auto spread = [](std::uint64_t x) {  // 21 bits -> every third bit
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
  };
  std::vector<std::pair<std::uint64_t, std::int64_t>> key(static_cast<std::size_t>(m));
  for (std::int64_t i = 0; i < m; ++i) {
    const double* q = Q + 3 * i;
    std::uint64_t code = ~std::uint64_t(0);
    if (std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2])) {
      std::uint64_t c[3];
      for (int a = 0; a < 3; ++a) {
        const double u = std::min(2097151.0, std::max(0.0, (q[a] - lo[a]) * scale[a]));
        c[a] = std::uint64_t(u);
      }
      code = spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2;
    }
    key[std::size_t(i)] = {code, i};
  }
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel)
    tbb::parallel_sort(key.begin(), key.end());
  else
#endif
    std::sort(key.begin(), key.end());
  (void)parallel;
  order.resize(std::size_t(m));
  for (std::int64_t i = 0; i < m; ++i) order[std::size_t(i)] = key[std::size_t(i)].second;
}

// Locate every query (in Morton order, each walk from the previous cell); `emit(i, loc)` for
// each query row i.  `start` (optional, one cell per query) replaces the previous cell.
template <class I, class Emit>
void locate_all(const Locator<I>& L, const double* Q, std::int64_t m, const std::int64_t* start,
                bool parallel, const Emit& emit) {
  std::vector<std::int64_t> order;
  if (start == nullptr) morton_order(Q, m, order, parallel);
  auto block = [&](std::int64_t b, std::int64_t e) {
    std::int64_t prev = 0;
    for (std::int64_t k = b; k < e; ++k) {
      const std::int64_t i = start ? k : order[std::size_t(k)];
      const Location loc = L.locate(Q + 3 * i, start ? start[i] : prev);
      if (loc.cell >= 0) prev = loc.cell;
      emit(i, loc);
    }
  };
#ifdef CGAL_LINKED_WITH_TBB
  if (parallel && m > kQueryBlock) {
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, m, kQueryBlock),
                      [&](const tbb::blocked_range<std::int64_t>& r) {
                        block(r.begin(), r.end());
                      });
    return;
  }
#endif
  block(0, m);
}

}  // namespace as3d
