// manifold.hpp -- the compiled passes of alphashape3d_plugins/manifold.py (the manifold repair
// of the boundary of a union of tetrahedra) and of the outward orientation of its faces
// (boundary.py / orient.py with an exact triangulation): one pass over the half-edges and
// corners each, instead of numpy's gathers and sorts.  Every function computes exactly what
// the numpy code it replaces computes, on every input the numpy code accepts without an
// IndexError (the same arithmetic, including on tables that are not consistent: the "0 when
// absent" column of manifold._local, the sums that give a cell's fourth vertex, the last write
// winning), so that the numpy code stays the fallback and the oracle.  Indices out of range
// throw std::invalid_argument (the Python wrappers then run the numpy code).  The exception is
// repair_mesh (all of split_nonmanifold in one call), which computes the same where the table
// is a consistent complex and declines (returns false) wherever it is not, so that the passes
// one by one decide there.
//
// Index arrays: the cell tables (cells, neighbours) of type I, the faces and their cells of
// type J, each int32 or int64.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "buffer.hpp"
#include "graph.hpp"

// Phase timers for a profiling build (a harness defines REPAIR_TICK before the include).
#ifndef REPAIR_TICK
#define REPAIR_TICK(name) ((void)0)
#endif

namespace as3d {
namespace repair {

// Safety bound on the cells around one edge (manifold.MAX_CYCLE): a walk that needs that many
// steps raises, as the numpy loop's ``for ... else``.
constexpr std::int64_t kMaxCycle = std::int64_t(1) << 16;

[[noreturn]] inline void out_of_range(const char* what, std::int64_t i) {
  throw std::invalid_argument(std::string(what) + " out of range at " + std::to_string(i));
}

// manifold._local: the column of v in a cell's row, 0 when absent (the numpy formula, which
// sums the matches of columns 1..3).
template <class I>
inline int local_col(const I* row, std::int64_t v) {
  return int(std::int64_t(row[1]) == v) + 2 * int(std::int64_t(row[2]) == v) +
         3 * int(std::int64_t(row[3]) == v);
}

template <class I>
inline std::int64_t row_sum(const I* row) {
  return std::int64_t(row[0]) + std::int64_t(row[1]) + std::int64_t(row[2]) +
         std::int64_t(row[3]);
}

// manifold._Faces: the boundary faces, their solid cells, the column of the cell opposite each
// face, and the map 4 * cell + column -> face (checked on every lookup).
template <class I, class J>
struct Faces {
  const J* faces;
  const J* face_cell;
  std::int64_t nf;
  const I* cells;
  const I* nb;
  std::int64_t nt;
  const bool* solid;
  const std::int8_t* local;  // nf entries
  const std::int32_t* map;   // 4 nt entries
  // Or (map null) the faces of every cell as lists: first[c] its last face (-1: none),
  // chain[f] the face of f's cell before f (-1: none): the second constructor.
  const std::int32_t* first = nullptr;
  const std::int32_t* chain = nullptr;

  // Over the caller's local[] (nf) and map[] (4 nt, zeroed: an entry never written reads as
  // face 0, which the lookup's check refuses, as the checks of numpy's np.empty map), filled
  // when build, else as a previous build left them.
  Faces(const J* faces_, const J* face_cell_, std::int64_t nf_, const I* cells_, const I* nb_,
        std::int64_t nt_, const bool* solid_, std::int8_t* local_, std::int32_t* map_,
        bool build)
      : faces(faces_), face_cell(face_cell_), nf(nf_), cells(cells_), nb(nb_), nt(nt_),
        solid(solid_), local(local_), map(map_) {
    if (nf >= std::int64_t(std::numeric_limits<std::int32_t>::max()))
      throw std::invalid_argument("too many faces for the compiled repair");
    for (std::int64_t f = 0; f < nf; ++f) {
      const std::int64_t c = std::int64_t(face_cell[f]);
      if (c < 0 || c >= nt) out_of_range("face_cell", f);
      if (!build) {
        if (local[f] < 0 || local[f] > 6) out_of_range("local", f);
        continue;
      }
      const I* row = cells + 4 * c;
      const std::int64_t opp = row_sum(row) - std::int64_t(faces[3 * f]) -
                               std::int64_t(faces[3 * f + 1]) - std::int64_t(faces[3 * f + 2]);
      const int col = local_col(row, opp);
      local_[f] = std::int8_t(col);
      if (4 * c + col >= 4 * nt) out_of_range("face map", f);
      map_[4 * c + col] = std::int32_t(f);
    }
  }

  // The faces of every cell as lists instead of the dense map (first_[] nt, chain_[] nf
  // entries): a quarter of the map's memory, so a quarter of its page faults (the map's
  // first touch cost more than its writes at 1e6 points).  The same lookups as the map where
  // every face is a face of its cell (column <= 3; else this throws std::invalid_argument):
  // the face found is the last one written at (cell, column), as the map's last write.
  Faces(const J* faces_, const J* face_cell_, std::int64_t nf_, const I* cells_, const I* nb_,
        std::int64_t nt_, const bool* solid_, std::int8_t* local_, std::int32_t* first_,
        std::int32_t* chain_)
      : faces(faces_), face_cell(face_cell_), nf(nf_), cells(cells_), nb(nb_), nt(nt_),
        solid(solid_), local(local_), map(nullptr), first(first_), chain(chain_) {
    if (nf >= std::int64_t(std::numeric_limits<std::int32_t>::max()))
      throw std::invalid_argument("too many faces for the compiled repair");
    for (std::int64_t c = 0; c < nt; ++c) first_[c] = -1;
    for (std::int64_t f = 0; f < nf; ++f) {
      const std::int64_t c = std::int64_t(face_cell[f]);
      if (c < 0 || c >= nt) out_of_range("face_cell", f);
      const I* row = cells + 4 * c;
      const std::int64_t opp = row_sum(row) - std::int64_t(faces[3 * f]) -
                               std::int64_t(faces[3 * f + 1]) - std::int64_t(faces[3 * f + 2]);
      const int col = local_col(row, opp);
      if (col > 3) out_of_range("face not of its cell", f);
      local_[f] = std::int8_t(col);
      chain_[f] = first_[c];
      first_[c] = std::int32_t(f);
    }
  }

  const I* row(std::int64_t c) const { return cells + 4 * c; }

  // The face at (cell, col), -1 where none (not checked against the cell: see half_edge).
  std::int64_t face_at(std::int64_t cell, int col) const {
    if (first) {
      if (cell < 0 || cell >= nt || col > 3) out_of_range("face list lookup", cell);
      for (std::int64_t f = first[cell]; f >= 0; f = chain[f])
        if (local[f] == col) return f;
      return -1;
    }
    const std::int64_t i = 4 * cell + col;
    if (i < 0 || i >= 4 * nt) out_of_range("face map lookup", cell);
    return map[i];
  }

  // The half-edge of boundary face (cell, col) whose edge is opposite its vertex q; -1 where
  // (cell, col) is not a boundary face.
  std::int64_t half_edge(std::int64_t cell, int col, std::int64_t q) const {
    const std::int64_t f = face_at(cell, col);
    if (f < 0 || f >= nf) return -1;
    if (std::int64_t(face_cell[f]) != cell || local[f] != col) return -1;
    int kq = 0;
    for (int k = 0; k < 3; ++k)
      if (std::int64_t(faces[3 * f + k]) == q) {
        kq = k;
        break;
      }
    return 3 * f + (kq + 1) % 3;
  }

  struct End {
    std::int64_t c, p, q, n;
  };

  // manifold._walk for one walk around edge (a, b) from cell c entered through its face with
  // vertex p: through solid cells (stop_solid false) or non-solid ones (true; every cell counts
  // as non-solid when all_empty), to the last cell before the others or the outside.
  End walk(std::int64_t c, std::int64_t p, std::int64_t a, std::int64_t b, bool stop_solid,
           bool all_empty = false) const {
    for (std::int64_t k = 1; k < kMaxCycle; ++k) {
      const I* r = row(c);
      const int jp = local_col(r, p);
      if (4 * c + jp >= 4 * nt) out_of_range("neighbors lookup", c);
      const std::int64_t nxt = std::int64_t(nb[4 * c + jp]);
      const std::int64_t q = row_sum(r) - a - b - p;
      const bool inside = nxt >= 0;
      if (nxt >= nt) out_of_range("neighbors", c);
      const bool sol = inside && !all_empty && solid[nxt];
      const bool go = inside && (sol != stop_solid);
      if (!go) return {c, p, q, nxt};
      c = nxt;
      p = q;
    }
    throw std::runtime_error("a walk around an edge did not close: inconsistent neighbour table");
  }

  void ends(std::int64_t h, std::int64_t& a, std::int64_t& b, std::int64_t& x,
            std::int64_t& f) const {
    f = h / 3;
    const std::int64_t k = h % 3;
    a = std::int64_t(faces[3 * f + k]);
    b = std::int64_t(faces[3 * f + (k + 1) % 3]);
    x = std::int64_t(faces[3 * f + (k + 2) % 3]);
  }

  // manifold._solid: the partner of half-edge h across its solid wedge (-1: none found).
  std::int64_t solid_twin(std::int64_t h) const {
    std::int64_t a, b, x, f;
    ends(h, a, b, x, f);
    const End e = walk(std::int64_t(face_cell[f]), x, a, b, false);
    return half_edge(e.c, local_col(row(e.c), e.p), e.q);
  }

  // manifold.empty_twins for one half-edge: the partner across its empty wedge (-1: none).
  std::int64_t empty_twin(std::int64_t h) const {
    std::int64_t a, b, x, f;
    ends(h, a, b, x, f);
    const std::int64_t s = std::int64_t(face_cell[f]);
    if (4 * s + local[f] >= 4 * nt) out_of_range("neighbors lookup", s);
    const std::int64_t e = std::int64_t(nb[4 * s + local[f]]);
    if (e >= nt) out_of_range("neighbors", s);
    const End w = walk(e >= 0 ? e : s, x, a, b, true);
    if (e >= 0 && w.n >= 0) {  // reached a solid cell: its face (a, b, q) is the partner
      const std::int64_t opp = row_sum(row(w.n)) - a - b - w.q;
      return half_edge(w.n, local_col(row(w.n), opp), w.q);
    }
    // The open cycle: to its other end through every cell, then back through non-solid ones.
    const End end = walk(s, x, a, b, true, true);
    if (solid[end.c]) return half_edge(end.c, local_col(row(end.c), end.p), end.q);
    const End w2 = walk(end.c, end.q, a, b, true);
    const std::int64_t n2 = w2.n < 0 ? 0 : w2.n;
    const std::int64_t opp = row_sum(row(n2)) - a - b - w2.q;
    const std::int64_t got = half_edge(n2, local_col(row(n2), opp), w2.q);
    return w2.n >= 0 ? got : -1;
  }
};

// The half-edges grouped by undirected edge, as mesh.half_edges (graph.hpp's group_by_edge
// over the faces' half-edges h = 3 f + k, from faces[h] to the next corner of its face).
template <class J, class K>
void group_half_edges(const J* faces, std::int64_t nf, std::int64_t nv, std::int64_t* start,
                      HalfEdgeKey<K>* ent) {
  auto ends = [&](std::int64_t h, std::int64_t& s, std::int64_t& d) {
    s = std::int64_t(faces[h]);
    d = std::int64_t(faces[h % 3 == 2 ? h - 2 : h + 1]);
  };
  group_by_edge(nv, 3 * nf, ends, start, ent);
}

// The pairs of the edges of two faces (twin[]), the half-edges of the edges of more than two
// faces with their edge's number (group_h, group_id; edges numbered in key order), those of
// them with src < dst (fwd), and the edges of one face (counted in lost).
template <class J, class K>
void group_edges(const J* faces, std::int64_t nf, std::int64_t nv, std::int64_t* twin,
                 std::vector<std::int64_t>& group_h, std::vector<std::int64_t>& group_id,
                 std::vector<std::int64_t>& fwd, std::int64_t& lost) {
  const std::int64_t nh = 3 * nf;
  std::vector<std::int64_t> start(static_cast<std::size_t>(nv) + 1);
  Buf<HalfEdgeKey<K>> ent(static_cast<std::size_t>(nh), 0);
  group_half_edges(faces, nf, nv, start.data(), ent.data());
  std::int64_t gid = 0;
  std::int64_t i = 0;
  for (std::int64_t v = 0; v < nv; ++v) {
    const std::int64_t end = start[std::size_t(v)];  // the end of vertex v's bucket
    while (i < end) {
      std::int64_t j = i + 1;
      while (j < end && ent[std::size_t(j)].hi == ent[std::size_t(i)].hi) ++j;
      const std::int64_t cnt = j - i;
      if (cnt == 2) {
        const std::int64_t h0 = std::int64_t(ent[std::size_t(i)].h);
        const std::int64_t h1 = std::int64_t(ent[std::size_t(i) + 1].h);
        twin[h0] = h1;
        twin[h1] = h0;
      } else if (cnt > 2) {
        for (std::int64_t t = i; t < j; ++t) {
          const std::int64_t h = std::int64_t(ent[std::size_t(t)].h);
          group_h.push_back(h);
          group_id.push_back(gid);
          // src < dst: the larger end is the destination
          if (std::int64_t(faces[h]) < std::int64_t(ent[std::size_t(t)].hi)) fwd.push_back(h);
        }
      } else {
        ++lost;
      }
      ++gid;
      i = j;
    }
  }
}

// Largest vertex id + 1 (ids checked >= 0).
template <class J>
std::int64_t vertex_count(const J* faces, std::int64_t nh) {
  std::int64_t nv = 0;
  for (std::int64_t h = 0; h < nh; ++h) {
    const std::int64_t v = std::int64_t(faces[h]);
    if (v < 0) out_of_range("faces", h / 3);
    if (v + 1 > nv) nv = v + 1;
  }
  return nv;
}

// The fans: lab[c] (3 F) the smallest corner of c's orbit under "next corner around the
// vertex" (next(c) = the corner after twin[c] in its face; a permutation of the corners).
// Returns whether every orbit stays at one vertex.
// (Check false: known, no reads of the faces.)  T: int64, or int32 when 3 F fits.
template <class J, bool Check = true, class T>
bool label_fans(const J* faces, std::int64_t nh, const T* twin, T* lab) {
  for (std::int64_t c = 0; c < nh; ++c) lab[c] = -1;
  bool same_vertex = true;
  for (std::int64_t c = 0; c < nh; ++c) {
    if (lab[c] >= 0) continue;
    const J vc = Check ? faces[c] : J(0);
    std::int64_t d = c;
    do {
      lab[d] = T(c);
      if (Check) same_vertex &= faces[d] == vc;
      const std::int64_t t = twin[d];
      d = t - t % 3 + (t % 3 + 1) % 3;
    } while (d != c);
  }
  return same_vertex;
}

// manifold._crowded on one edge: the half-edges group_h[b, e) of one edge; true when two of its
// pairs (one half-edge h < twin[h] each) join the same two vertex copies.
template <class T>
bool crowded_edge(const T* twin, const T* lab, const std::int64_t* group_h, std::size_t b,
                  std::size_t e,
                         std::vector<std::pair<std::int64_t, std::int64_t>>& ends) {
  ends.clear();
  bool same = false;
  for (std::size_t j = b; j < e; ++j) {
    const std::int64_t h = group_h[j];
    if (!(h < twin[h])) continue;
    const std::int64_t u = lab[h], v = lab[h - h % 3 + (h % 3 + 1) % 3];
    const std::pair<std::int64_t, std::int64_t> key{u < v ? u : v, u < v ? v : u};
    for (const auto& o : ends) same = same || o == key;
    ends.push_back(key);
  }
  return same;
}

// The first part of manifold.split_nonmanifold, up to the rounds: twin[] (3 F) pairs every
// half-edge of an edge of two faces with the other, and every half-edge of an edge of 2k > 2
// faces with the one across its solid wedge (walked from the half-edges with src < dst, the
// partners written after, as numpy's two fancy assignments); lab[] (3 F) the orbit label of
// every corner under "next corner around the vertex" when that map is a permutation (returns
// false, lab untouched, otherwise: the caller runs the pointer doubling); group_h, group_id the
// half-edges of the edges of more than two faces (in edge order) and their edge's number among
// all edges; crowded (with lab) the edges among them whose pairs still join the same two
// vertex copies (manifold._crowded); lost the count manifold.py warns about.
template <class I, class J>
bool pair_half_edges(const Faces<I, J>& fc, std::int64_t* twin, std::int64_t* lab,
                     std::vector<std::int64_t>& group_h, std::vector<std::int64_t>& group_id,
                     std::vector<std::int64_t>& crowded, std::int64_t& lost) {
  const std::int64_t nh = 3 * fc.nf;
  const J* faces = fc.faces;
  const std::int64_t nv = vertex_count(faces, nh);
  for (std::int64_t h = 0; h < nh; ++h) twin[h] = h;
  lost = 0;
  std::vector<std::int64_t> fwd;
  if (nh < (std::int64_t(1) << 32) && nv < (std::int64_t(1) << 32))
    group_edges<J, std::uint32_t>(faces, fc.nf, nv, twin, group_h, group_id, fwd, lost);
  else
    group_edges<J, std::uint64_t>(faces, fc.nf, nv, twin, group_h, group_id, fwd, lost);
  std::vector<std::int64_t> part(fwd.size());
  for (std::size_t i = 0; i < fwd.size(); ++i) part[i] = fc.solid_twin(fwd[i]);
  for (std::size_t i = 0; i < fwd.size(); ++i)
    if (part[i] >= 0) twin[fwd[i]] = part[i];
  for (std::size_t i = 0; i < fwd.size(); ++i) {
    if (part[i] >= 0)
      twin[part[i]] = fwd[i];
    else
      ++lost;
  }
  std::int64_t not_involution = 0;
  for (std::int64_t h = 0; h < nh; ++h)
    if (twin[twin[h]] != h) ++not_involution;
  lost += not_involution;
  // Fans: next(c) = the corner after twin[c] in its face (at c's vertex for a consistent
  // table); when a permutation, every orbit is labelled by its smallest corner.
  auto next = [&](std::int64_t c) {
    const std::int64_t t = twin[c];
    return t - t % 3 + (t % 3 + 1) % 3;
  };
  if (not_involution) {  // (an involution makes next a permutation)
    std::vector<std::uint8_t> hit(std::size_t(nh), 0);
    for (std::int64_t c = 0; c < nh; ++c) {
      std::uint8_t& x = hit[std::size_t(next(c))];
      if (x) return false;
      x = 1;
    }
  }
  label_fans(faces, nh, twin, lab);
  // manifold._crowded on every group: the edges whose pairs (one half-edge h < twin[h] each)
  // still join the same two vertex copies, ascending.
  std::vector<std::pair<std::int64_t, std::int64_t>> ends;
  for (std::size_t i = 0; i < group_h.size();) {
    std::size_t j = i;
    while (j < group_h.size() && group_id[j] == group_id[i]) ++j;
    if (crowded_edge(twin, lab, group_h.data(), i, j, ends)) crowded.push_back(group_id[i]);
    i = j;
  }
  return true;
}

// The end of manifold.split_nonmanifold: the copies of the vertices numbered by input vertex,
// then by first corner (a stable counting sort of the fans' roots by vertex).  new_faces[]
// (3 F) the corners' copies, vertex[] the input vertex of each copy.  Returns false (outputs
// unspecified) when some corner's fan root lies at another vertex: the caller then runs
// manifold._keep_fans_at_their_vertex and numbers again.  Labels that are not fan roots
// (lab[lab[c]] != lab[c]) throw.
template <class J>
bool number_copies(const J* faces, std::int64_t nf, const std::int64_t* lab,
                   std::int64_t* new_faces, std::vector<std::int64_t>& vertex) {
  const std::int64_t nh = 3 * nf;
  const std::int64_t nv = vertex_count(faces, nh);
  std::vector<std::int64_t> pos(std::size_t(nv) + 1, 0);
  std::int64_t n_roots = 0;
  for (std::int64_t c = 0; c < nh; ++c)
    if (lab[c] == c) {
      ++pos[std::size_t(faces[c]) + 1];
      ++n_roots;
    }
  for (std::int64_t v = 0; v < nv; ++v) pos[std::size_t(v) + 1] += pos[std::size_t(v)];
  vertex.assign(std::size_t(n_roots), 0);
  // new_faces[] holds each root's rank first (roots only), then every corner's (in place: a
  // root's entry keeps its rank, as its own root).
  for (std::int64_t c = 0; c < nh; ++c)
    if (lab[c] == c) {
      const std::int64_t v = std::int64_t(faces[c]);
      const std::int64_t rank = pos[std::size_t(v)]++;
      vertex[std::size_t(rank)] = v;
      new_faces[c] = rank;
    }
  for (std::int64_t c = 0; c < nh; ++c) {
    const std::int64_t r = lab[c];
    if (r < 0 || r >= nh || lab[r] != r) out_of_range("fan labels (not orbit roots)", c);
    if (faces[r] != faces[c]) return false;
    new_faces[c] = new_faces[r];
  }
  return true;
}

// ---- The repair rounds (manifold.split_nonmanifold's loop), compiled --------------------------
//
// After the solid-wedge pairing, an edge is *crowded* when two of its pairs still join the same
// two vertex copies (manifold._crowded).  Each round re-matches every crowded edge's faces in
// their cyclic order around the edge by the next non-crossing matching of its *choice* counter
// (manifold._match), relabels the fans through the re-paired corners and checks the edges at
// the vertices it touched.  The step of an edge's choice in round r (manifold.round_step, the
// same in numpy) is 1 in rounds 0 and 1 (the empty-wedge rotation, which settles nearly all)
// and afterwards 1 + (a splitmix64 hash of r and the edge's two vertex ids) mod (2**20 - 1): a
// counter-based hash, so that edges that interact do not step in lockstep (a deterministic +1
// for all cycled at 1e6 points) and the kernel and numpy draw the same steps whatever order
// they number and visit the edges in.

// splitmix64's output function (Steele, Lea, Flood 2014; Vigna's reference constants).
inline std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// manifold.round_step: how far the choice of the edge (lo, hi) (its vertex ids, lo < hi) moves
// in round `rnd`.
inline std::int64_t round_step(std::int64_t rnd, std::int64_t lo, std::int64_t hi) {
  if (rnd < 2) return 1;
  const std::uint64_t z = splitmix64(splitmix64(splitmix64(std::uint64_t(rnd)) ^
                                                std::uint64_t(lo)) ^ std::uint64_t(hi));
  return 1 + std::int64_t(z % ((std::uint64_t(1) << 20) - 1));
}

// manifold._matchings: every non-crossing perfect matching of n points on a circle as a
// partner table, the two rotations first, then the others in the order of the recursion
// (point 0 with 1, 3, 5, ...; inside, then outside).  Tabulated for n = 4 .. 12.
constexpr int kMaxTabulated = 12;

inline void matchings_rec(const std::vector<int>& pts,
                          std::vector<std::vector<std::pair<int, int>>>& out) {
  if (pts.empty()) {
    out.emplace_back();
    return;
  }
  for (std::size_t j = 1; j < pts.size(); j += 2) {
    std::vector<std::vector<std::pair<int, int>>> inner, outer;
    matchings_rec(std::vector<int>(pts.begin() + 1, pts.begin() + std::ptrdiff_t(j)), inner);
    matchings_rec(std::vector<int>(pts.begin() + std::ptrdiff_t(j) + 1, pts.end()), outer);
    for (const auto& a : inner)
      for (const auto& b : outer) {
        std::vector<std::pair<int, int>> m{{pts[0], pts[j]}};
        m.insert(m.end(), a.begin(), a.end());
        m.insert(m.end(), b.begin(), b.end());
        out.push_back(std::move(m));
      }
  }
}

inline std::vector<std::vector<int>> make_matchings(int n) {
  std::vector<int> pts(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) pts[std::size_t(i)] = i;
  std::vector<std::vector<std::pair<int, int>>> all;
  matchings_rec(pts, all);
  std::vector<std::vector<int>> out(2, std::vector<int>(static_cast<std::size_t>(n)));
  for (int i = 0; i < n; ++i) {
    out[0][std::size_t(i)] = i % 2 == 0 ? i + 1 : i - 1;
    out[1][std::size_t(i)] = i % 2 == 0 ? (i + n - 1) % n : (i + 1) % n;
  }
  for (const auto& m : all) {
    std::vector<int> t(static_cast<std::size_t>(n));
    for (const auto& p : m) {
      t[std::size_t(p.first)] = p.second;
      t[std::size_t(p.second)] = p.first;
    }
    if (t != out[0] && t != out[1]) out.push_back(std::move(t));
  }
  return out;
}

inline const std::vector<std::vector<int>>& matchings(int n) {
  static const std::vector<std::vector<std::vector<int>>> tables = [] {
    std::vector<std::vector<std::vector<int>>> t(kMaxTabulated + 1);
    for (int n = 4; n <= kMaxTabulated; n += 2) t[std::size_t(n)] = make_matchings(n);
    return t;
  }();
  return tables[std::size_t(n)];
}

// manifold._match for one edge of n half-edges in cyclic order: the partner of position i
// under matching `choice` (the two rotations alternate beyond the tabulated sizes).
inline std::int64_t match_partner(std::int64_t n, std::int64_t choice, std::int64_t i) {
  if (n >= 4 && n <= kMaxTabulated && n % 2 == 0) {
    const auto& tab = matchings(int(n));
    return tab[std::size_t(choice % std::int64_t(tab.size()))][std::size_t(i)];
  }
  const std::int64_t m = n > 1 ? n : 1;
  return ((i % 2 == 0) == (choice % 2 == 0)) ? (i + 1) % m : (i - 1 + m) % m;
}

// The number of rounds manifold.split_nonmanifold runs at most.
constexpr std::int64_t kMaxRounds = 96;

// The rounds of manifold.split_nonmanifold on twin[] and lab[] (in place) from the solid-wedge
// pairing: edge g of more than two faces holds the half-edges group_h[gbeg[g], gbeg[g + 1])
// (ascending), bad the edges crowded after the pairing (ascending g), lab the fans' smallest
// corners, every fan at one vertex.  Returns the rounds run, with left the edges still crowded
// after the last; or -1 (twin and lab then partly rewritten) where the table is not the
// consistent complex the compiled rounds assume -- a walk around an edge that leaves the
// edge's half-edges or does not close, faces around an edge that do not alternate in
// direction, an empty-wedge walk that throws: the caller then runs numpy's rounds, which
// decide (the same result where this returns >= 0, tests/test_mesh_kernel.py).
template <class I, class J, class T>
std::int64_t repair_rounds(const Faces<I, J>& fc, T* twin, T* lab,
                           const std::vector<std::int64_t>& group_h,
                           const std::vector<std::size_t>& gbeg,
                           const std::vector<std::int64_t>& glo,
                           const std::vector<std::int64_t>& ghi, std::int64_t nl,
                           std::vector<std::size_t> bad, std::int64_t& left) {
  left = 0;
  if (bad.empty()) return 0;
  const J* faces = fc.faces;
  const std::int64_t nh = 3 * fc.nf;
  auto dst = [&](std::int64_t h) { return std::int64_t(faces[h % 3 == 2 ? h - 2 : h + 1]); };
  auto next = [&](std::int64_t c) {
    const std::int64_t t = twin[c];
    return t - t % 3 + (t % 3 + 1) % 3;
  };
  const std::size_t ng = gbeg.size() - 1;
  // The edges at every vertex: a counting sort of both ends (glo, ghi: the grouping's vertex
  // numbers) of every edge.
  std::vector<std::int64_t> vstart(std::size_t(nl) + 1, 0);
  for (std::size_t g = 0; g < ng; ++g) {
    ++vstart[std::size_t(glo[g]) + 1];
    ++vstart[std::size_t(ghi[g]) + 1];
  }
  for (std::int64_t v = 0; v < nl; ++v) vstart[std::size_t(v) + 1] += vstart[std::size_t(v)];
  std::vector<std::int64_t> fill(vstart.begin(), vstart.end() - 1);
  std::vector<std::int64_t> vedges(2 * ng);
  for (std::size_t g = 0; g < ng; ++g) {
    vedges[std::size_t(fill[std::size_t(glo[g])]++)] = std::int64_t(g);
    vedges[std::size_t(fill[std::size_t(ghi[g])]++)] = std::int64_t(g);
  }
  // Per edge: its choice, its half-edges in cyclic order (cyc[gbeg[g] + i]; size -1 until
  // made, 0 where the walk did not close), the round it was last queued for a check.
  std::vector<std::int64_t> choice(ng, 0), cyc(group_h.size());
  std::vector<std::int64_t> size(ng, -1), stamp(ng, -1);
  // manifold._cyclic for edge g: from the half-edge whose face's third vertex (off the edge)
  // is smallest, alternately across the solid and the empty wedge; the cycle, and so the
  // matchings numbered from its start, then do not depend on the order of the faces (the
  // tiled mesh's come in another order).  False: leave it to numpy.  (Made when g is first
  // crowded, before any round re-pairs it: twin[] still holds its solid pairing, choice 0.)
  auto third = [&](std::int64_t h) { return std::int64_t(faces[h - h % 3 + (h % 3 + 2) % 3]); };
  auto cyclic = [&](std::size_t g) -> bool {
    const std::size_t b = gbeg[g], e = gbeg[g + 1];
    const std::int64_t n = std::int64_t(e - b);
    auto index = [&](std::int64_t h) -> std::int64_t {  // position in the edge, -2: elsewhere
      for (std::size_t j = b; j < e; ++j)
        if (group_h[j] == h) return std::int64_t(j - b);
      return -2;
    };
    std::int64_t first = 0, lowest = third(group_h[b]);
    for (std::size_t j = b + 1; j < e; ++j) {
      const std::int64_t x = third(group_h[j]);
      if (x < lowest) lowest = x, first = std::int64_t(j - b);
    }
    std::int64_t cur = first;
    for (std::int64_t step = 0; step < n; ++step) {
      if (cur < 0) break;
      cyc[b + std::size_t(step)] = group_h[b + std::size_t(cur)];
      std::int64_t nxt;
      if (step % 2 == 0) {
        nxt = index(twin[group_h[b + std::size_t(cur)]]);
      } else {
        std::int64_t t;
        try {
          t = fc.empty_twin(group_h[b + std::size_t(cur)]);
        } catch (const std::exception&) {
          return false;
        }
        nxt = t >= 0 ? index(t) : -1;
      }
      if (nxt == -2) return false;
      cur = nxt;
    }
    if (cur != first) {
      size[g] = 0;
      return true;
    }
    // around a consistent edge the faces alternate a -> b, b -> a, each once (so that every
    // matching pairs opposite half-edges and the fans stay at their vertex)
    if (n % 2) return false;
    const std::int64_t s0 = std::int64_t(faces[cyc[b]]), d0 = dst(cyc[b]);
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t h = cyc[b + std::size_t(i)];
      const std::int64_t s = std::int64_t(faces[h]), d = dst(h);
      if (i % 2 == 0 ? (s != s0 || d != d0) : (s != d0 || d != s0)) return false;
      for (std::int64_t k = 0; k < i; ++k)
        if (cyc[b + std::size_t(k)] == h) return false;
    }
    size[g] = n;
    return true;
  };
  std::vector<std::size_t> check;
  std::vector<std::int64_t> orbit, touched;
  std::vector<std::pair<std::int64_t, std::int64_t>> ends;
  std::int64_t rnd = 0;
  for (; rnd < kMaxRounds && !bad.empty(); ++rnd) {
    for (const std::size_t g : bad)
      if (size[g] < 0 && !cyclic(g)) return -1;
    for (const std::size_t g : bad) {
      const std::int64_t h0 = group_h[gbeg[g]], a = std::int64_t(faces[h0]), d = dst(h0);
      choice[g] += round_step(rnd, std::min(a, d), std::max(a, d));
      const std::size_t b = gbeg[g];
      const std::int64_t n = size[g];
      for (std::int64_t i = 0; i < n; ++i)
        twin[cyc[b + std::size_t(i)]] = T(cyc[b + std::size_t(match_partner(n, choice[g], i))]);
    }
    // Relabel the fans through the re-paired corners (every corner of a bad edge's
    // half-edges, at its source): each by its smallest corner, as before; each fan once (its
    // labels are -1 - label until all are done).
    touched.clear();
    for (const std::size_t g : bad)
      for (std::size_t j = gbeg[g]; j < gbeg[g + 1]; ++j) {
        const std::int64_t c = group_h[j];
        if (lab[c] < 0) continue;
        orbit.clear();
        std::int64_t m = c, d = c;
        do {
          orbit.push_back(d);
          if (d < m) m = d;
          d = next(d);
          if (std::int64_t(orbit.size()) > nh) return -1;
        } while (d != c);
        for (const std::int64_t o : orbit) lab[o] = T(-1 - m);
        touched.insert(touched.end(), orbit.begin(), orbit.end());
      }
    for (const std::int64_t o : touched) lab[o] = T(-1 - lab[o]);
    // Check the edges at the vertices of the bad ones (the others keep their verdict).
    check.clear();
    for (const std::size_t g : bad)
      for (const std::int64_t v : {glo[g], ghi[g]})
        for (std::int64_t k = vstart[std::size_t(v)]; k < vstart[std::size_t(v) + 1]; ++k) {
          const std::size_t g2 = std::size_t(vedges[std::size_t(k)]);
          if (stamp[g2] == rnd) continue;
          stamp[g2] = rnd;
          check.push_back(g2);
        }
    std::sort(check.begin(), check.end());
    bad.clear();
    for (const std::size_t g : check)
      if (crowded_edge(twin, lab, group_h.data(), gbeg[g], gbeg[g + 1], ends)) bad.push_back(g);
  }
  left = std::int64_t(bad.size());
  return rnd;
}

// The half-edges grouped by undirected edge for repair_mesh: twin[] (3 F, preset to h) pairs
// the two half-edges of every edge of two faces; the half-edges of every edge of more than two
// faces go to group_h (ascending within an edge, edge g at group_h[gbeg[g], gbeg[g + 1])), those
// with src < dst of them also to fwd; single counts the edges of one face.  The edges come in
// no particular order (the rounds do not depend on it): the vertices are renumbered by first
// appearance in face order, so that faces near each other in the table (the triangle table
// follows the cells, which CGAL sorts along a space-filling curve) fall in nearby buckets of
// the counting sort and its scatter stays in cache (the input ids are in the points' order,
// random in space): loc[h] is the new number of faces[h], nl how many there are.
template <class J, class K, class T>
void group_edges_local(const J* faces, std::int64_t nf, const K* loc, K nl, T* twin,
                       std::vector<std::int64_t>& group_h, std::vector<std::size_t>& gbeg,
                       std::vector<std::int64_t>& fwd, std::vector<std::int64_t>& glo,
                       std::vector<std::int64_t>& ghi, std::int64_t& single,
                       std::int64_t& same_way) {
  const std::int64_t nh = 3 * nf;
  auto dst = [](std::int64_t h) { return h % 3 == 2 ? h - 2 : h + 1; };
  // graph.hpp's group_by_edge, with the direction of each half-edge (src > dst in the new
  // numbers) in the low bit of its entry (K holds 2 nh), so that the two half-edges of an
  // edge of two faces are known to run opposite ways without reading the faces again.
  std::vector<K> start(static_cast<std::size_t>(nl) + 1, 0);
  for (std::int64_t h = 0; h < nh; ++h) {
    const K sv = loc[std::size_t(h)], dv = loc[std::size_t(dst(h))];
    ++start[std::size_t(sv < dv ? sv : dv) + 1];
  }
  for (std::size_t v = 0; v < std::size_t(nl); ++v) start[v + 1] += start[v];
  Buf<HalfEdgeKey<K>> ent(static_cast<std::size_t>(nh), 0);
  for (std::int64_t h = 0; h < nh; ++h) {
    const K sv = loc[std::size_t(h)], dv = loc[std::size_t(dst(h))];
    ent[std::size_t(start[std::size_t(sv < dv ? sv : dv)]++)] = {
        sv < dv ? dv : sv, K((K(h) << 1) | K(sv > dv))};
  }
  std::size_t begin = 0;
  for (std::size_t v = 0; v < std::size_t(nl); ++v) {
    const std::size_t end = std::size_t(start[v]);
    for (std::size_t i = begin + 1; i < end; ++i) {  // stable: buckets hold a dozen entries
      const HalfEdgeKey<K> e = ent[i];
      std::size_t j = i;
      while (j > begin && ent[j - 1].hi > e.hi) {
        ent[j] = ent[j - 1];
        --j;
      }
      ent[j] = e;
    }
    begin = end;
  }
  REPAIR_TICK("sort half-edges by edge");
  std::size_t i = 0;
  for (std::size_t v = 0; v < std::size_t(nl); ++v) {
    const std::size_t end = std::size_t(start[v]);
    while (i < end) {
      std::size_t j = i + 1;
      while (j < end && ent[j].hi == ent[i].hi) ++j;
      const std::size_t cnt = j - i;
      if (cnt == 2) {
        const std::int64_t h0 = std::int64_t(ent[i].h >> 1), h1 = std::int64_t(ent[i + 1].h >> 1);
        twin[h0] = T(h1);
        twin[h1] = T(h0);
        same_way += (ent[i].h & 1) == (ent[i + 1].h & 1);
      } else if (cnt > 2) {
        gbeg.push_back(group_h.size());
        glo.push_back(std::int64_t(v));
        ghi.push_back(std::int64_t(ent[i].hi));
        for (std::size_t t = i; t < j; ++t) {
          const std::int64_t h = std::int64_t(ent[t].h >> 1);
          group_h.push_back(h);
          if (faces[h] < faces[dst(h)]) fwd.push_back(h);
        }
      } else {
        ++single;
      }
      i = j;
    }
  }
  gbeg.push_back(group_h.size());
}

// number_copies where every lab[c] is its fan's smallest corner at c's vertex (as repair_mesh
// made them, so no check), counting the roots per renumbered vertex (loc[], vid[] as
// repair_mesh_k made them: nearby counters for nearby faces) instead of per input vertex.
// The same numbering: by input vertex, then by first corner.
template <class J, class K, class T>
void number_copies_local(const J* faces, std::int64_t nh, std::int64_t nv, const K* vid,
                         const K* loc, K nl, const T* lab, std::int64_t* new_faces,
                         std::vector<std::int64_t>& vertex) {
  std::vector<std::int64_t> base(static_cast<std::size_t>(nl), 0);
  for (std::int64_t c = 0; c < nh; ++c)
    if (lab[c] == c) ++base[std::size_t(loc[c])];
  std::int64_t total = 0;  // the first copy of every vertex, in input order
  const K none = std::numeric_limits<K>::max();
  for (std::int64_t v = 0; v < nv; ++v) {
    const K x = vid[v];
    if (x == none) continue;
    const std::int64_t k = base[std::size_t(x)];
    base[std::size_t(x)] = total;
    total += k;
  }
  vertex.assign(std::size_t(total), 0);
  for (std::int64_t c = 0; c < nh; ++c)
    if (lab[c] == c) {
      const std::int64_t rank = base[std::size_t(loc[c])]++;
      vertex[std::size_t(rank)] = std::int64_t(faces[c]);
      new_faces[c] = rank;
    }
  for (std::int64_t c = 0; c < nh; ++c) new_faces[c] = new_faces[lab[c]];  // lab[c] <= c
}

// manifold.split_nonmanifold in one call: the pairing (as pair_half_edges), the rounds
// (repair_rounds) and the numbering of the copies (number_copies); new_faces[] (3 F) and
// vertex[] as number_copies gives them, rounds the rounds run, left the edges still crowded
// after them.  Returns false (outputs unspecified) unless the table is a consistent complex
// around every edge and vertex -- every half-edge finds its partner, the solid-wedge partners
// are the reverse half-edges of the same edge and distinct, every fan stays at its vertex, and
// what repair_rounds checks: the caller then runs the passes one by one (manifold_pairs and
// numpy's rounds), which decide.  Where this returns true, twin[] and lab[] are those of
// pair_half_edges (the same assignments, none of them overwritten), so the result is the same.
template <class I, class J, class K, class T>
bool repair_mesh_k(const Faces<I, J>& fc, std::int64_t nv, std::int64_t* new_faces,
                   std::vector<std::int64_t>& vertex, std::int64_t& rounds, std::int64_t& left) {
  const std::int64_t nh = 3 * fc.nf;
  const J* faces = fc.faces;
  // Vertices renumbered by first appearance (group_edges_local, number_copies_local).
  Buf<K> vid(static_cast<std::size_t>(nv), 0), loc(static_cast<std::size_t>(nh), 0);
  const K none = std::numeric_limits<K>::max();
  for (std::int64_t v = 0; v < nv; ++v) vid[std::size_t(v)] = none;
  K nl = 0;
  for (std::int64_t h = 0; h < nh; ++h) {
    K& x = vid[std::size_t(faces[h])];
    if (x == none) x = nl++;
    loc[std::size_t(h)] = x;
  }
  // twin[] and the fan labels lab[] in T (int32 where the corners fit: half the memory, so
  // half the first touches, of int64)
  Buf<T> twin(std::size_t(nh), 0), lab(std::size_t(nh), 0);
  for (std::int64_t h = 0; h < nh; ++h) twin[std::size_t(h)] = T(h);
  REPAIR_TICK("renumber vertices");
  std::vector<std::int64_t> group_h, fwd, glo, ghi;
  std::vector<std::size_t> gbeg;
  std::int64_t single = 0, same_way = 0;
  group_edges_local<J, K, T>(faces, fc.nf, loc.data(), nl, twin.data(), group_h, gbeg, fwd, glo,
                          ghi, single, same_way);
  REPAIR_TICK("pair two-face edges");
  if (single || same_way) return false;
  auto src = [&](std::int64_t h) { return std::int64_t(faces[h]); };
  auto dst = [&](std::int64_t h) { return std::int64_t(faces[h % 3 == 2 ? h - 2 : h + 1]); };
  // The solid-wedge walks read the tables only: in chunks on TBB threads (a walk that does not
  // close throws in its thread; TBB rethrows it here).
  std::vector<std::int64_t> part(fwd.size());
  const Chunks ch{fwd.size()};
  for_chunks(ch.count, [&](int c) {
    for (std::size_t k = ch.lo(c); k < ch.hi(c); ++k) part[k] = fc.solid_twin(fwd[k]);
  });
  for (std::size_t k = 0; k < fwd.size(); ++k) {
    const std::int64_t p = part[k];
    if (p < 0 || src(p) != dst(fwd[k]) || dst(p) != src(fwd[k])) return false;
  }
  for (std::size_t k = 0; k < fwd.size(); ++k) twin[std::size_t(fwd[k])] = T(part[k]);
  for (std::size_t k = 0; k < fwd.size(); ++k) twin[std::size_t(part[k])] = T(fwd[k]);
  for (std::size_t k = 0; k < fwd.size(); ++k)  // a partner found twice: overwritten
    if (twin[std::size_t(part[k])] != fwd[k]) return false;
  REPAIR_TICK("solid twins");
  // Every half-edge is now paired with one of the same edge running the other way (the edges
  // of two faces by same_way, the others by the checks above), so every fan stays at its
  // vertex.
  label_fans<J, false>(faces, nh, twin.data(), lab.data());
  REPAIR_TICK("fans");
  std::vector<std::size_t> bad;
  std::vector<std::pair<std::int64_t, std::int64_t>> ends;
  for (std::size_t g = 0; g + 1 < gbeg.size(); ++g)
    if (crowded_edge(twin.data(), lab.data(), group_h.data(), gbeg[g], gbeg[g + 1], ends))
      bad.push_back(g);
  REPAIR_TICK("crowded");
  rounds = repair_rounds(fc, twin.data(), lab.data(), group_h, gbeg, glo, ghi, std::int64_t(nl),
                         std::move(bad), left);
  REPAIR_TICK("rounds");
  if (rounds < 0) return false;
  number_copies_local(faces, nh, nv, vid.data(), loc.data(), nl, lab.data(), new_faces, vertex);
  REPAIR_TICK("number copies");
  return true;
}

template <class I, class J>
bool repair_mesh(const Faces<I, J>& fc, std::int64_t* new_faces, std::vector<std::int64_t>& vertex,
                 std::int64_t& rounds, std::int64_t& left) {
  const std::int64_t nh = 3 * fc.nf;
  const std::int64_t nv = vertex_count(fc.faces, nh);
  if (nh < (std::int64_t(1) << 31) - 1 && nv < (std::int64_t(1) << 32) - 1)
    return repair_mesh_k<I, J, std::uint32_t, std::int32_t>(fc, nv, new_faces, vertex, rounds,
                                                            left);
  return repair_mesh_k<I, J, std::uint64_t, std::int64_t>(fc, nv, new_faces, vertex, rounds,
                                                          left);
}

// boundary.boundary_faces with an exact triangulation (orient.outward_flip, exact=True): for
// the triangle rows[i], its solid cell (the first of triangle_tetra when solid, else the
// second), that cell's opposite vertex, and the triangle turned (columns 1 and 2 swapped)
// where (a, b, c, opposite) is an even permutation of the cell's row (orient.faces_into:
// the triangle faces into its cell).
template <class I, class R>
void outward_faces(const R* rows, std::int64_t m, const I* tri_vertices, const I* tri_tetra,
                   const I* tri_opposite, std::int64_t n_tri, const I* cells, std::int64_t nt,
                   const bool* solid, std::int64_t* faces, std::int64_t* face_cell,
                   std::int64_t* face_opposite) {
  // Rows are independent: chunks on TBB threads (an index out of range throws in its thread;
  // TBB rethrows one of them here).
  const Chunks ch{std::size_t(m)};
  for_chunks(ch.count, [&](int chunk) {
    for (std::int64_t i = std::int64_t(ch.lo(chunk)); i < std::int64_t(ch.hi(chunk)); ++i) {
      std::int64_t r = std::int64_t(rows[i]);
      if (r < 0) r += n_tri;
      if (r < 0 || r >= n_tri) out_of_range("rows", i);
      std::int64_t t0 = std::int64_t(tri_tetra[2 * r]);
      if (t0 < 0) t0 += nt;  // numpy's negative index, as solid[triangle_cells[:, 0]] reads it
      if (t0 < 0 || t0 >= nt) out_of_range("triangle_tetra", r);
      const int side = solid[t0] ? 0 : 1;
      const std::int64_t cell = std::int64_t(tri_tetra[2 * r + side]);
      const std::int64_t opp = std::int64_t(tri_opposite[2 * r + side]);
      if (cell < 0 || cell >= nt) out_of_range("solid cell", r);
      const I* row = cells + 4 * cell;
      const std::int64_t seq[4] = {std::int64_t(tri_vertices[3 * r]),
                                   std::int64_t(tri_vertices[3 * r + 1]),
                                   std::int64_t(tri_vertices[3 * r + 2]), opp};
      int pos[4];
      for (int k = 0; k < 4; ++k)
        pos[k] = int(std::int64_t(row[1]) == seq[k]) + 2 * int(std::int64_t(row[2]) == seq[k]) +
                 3 * int(std::int64_t(row[3]) == seq[k]);
      bool odd = false;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) odd ^= pos[a] > pos[b];
      faces[3 * i] = seq[0];
      faces[3 * i + 1] = odd ? seq[1] : seq[2];
      faces[3 * i + 2] = odd ? seq[2] : seq[1];
      face_cell[i] = cell;
      face_opposite[i] = opp;
    }
  });
}

}  // namespace repair
}  // namespace as3d
