// tile.hpp -- the triangles and edges a tile of alphashape3d_plugins.tiled keeps, cut from the
// spectrum's tables in one pass each (worker.build_tile did it in numpy: a dozen passes over
// millions of rows, and the page faults of their temporaries).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "buffer.hpp"

namespace as3d {

// One simplex table of the spectrum (triangles: C = 3, edges: C = 2), input rows as vertex
// ids; `cell`, `opp` and the cells for the triangles' orientation flag only.
template <class I>
struct SimplexTable {
  std::int64_t rows = 0, T = 0;
  const I* v = nullptr;     // (rows, C) sorted rows
  const bool* att = nullptr;
  const double *rho = nullptr, *mu = nullptr, *Mu = nullptr;
  const bool* hull = nullptr;
  const I* cell = nullptr;  // (rows, 2) the two cells, the first one always there
  const I* opp = nullptr;   // (rows, 2) each cell's vertex off the triangle
  const I* tet_v = nullptr;  // (T, 4) positively oriented
  const double* tet_rho = nullptr;
};

// The kept rows, in row order: those at the core (triangles: their lowest vertex in it;
// edges: either vertex) whose entry value (rho if unattached, else mu) is <= alpha_max.
template <class I>
struct KeptRows {
  Buf<I> v;                 // (k, C)
  Buf<std::uint8_t> flag;   // triangles: bit 0, the row faces into its first cell; bit 1,
                            // that cell's radius is the triangle's mu (else its Mu)
  Buf<bool> att;
  Buf<double> low, mu, Mu;  // entry value; mu and Mu inf above alpha_max (Mu: and on the hull)
  std::int64_t lowest_in_core = 0;  // kept rows whose lowest vertex is in the core
};

// Parity of the inversions of n ids (n <= 4).
template <class I>
inline bool odd_inversions(const I* r, int n) {
  bool odd = false;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) odd ^= r[i] > r[j];
  return odd;
}

template <int C, class I>
KeptRows<I> keep_rows(const SimplexTable<I>& t, const bool* core, std::int64_t n,
                      double alpha_max) {
  static_assert(C == 2 || C == 3, "triangles or edges");
  const double inf = std::numeric_limits<double>::infinity();
  auto at_core = [&](std::int64_t k) -> bool {
    bool any = false;
    for (int s = 0; s < (C == 3 ? 1 : C); ++s) {
      const std::int64_t a = t.v[C * k + s];
      if (a < 0 || a >= n)
        throw std::invalid_argument("vertices: " + std::to_string(a) + " in row " +
                                    std::to_string(k) + " is not in [0, " + std::to_string(n) +
                                    ")");
      any |= core[a];
    }
    return any;
  };
  // one pass, into buffers of all the rows, truncated to the kept ones (pages never
  // written are never faulted in)
  const std::size_t rows = std::size_t(t.rows);
  KeptRows<I> out;
  out.v = Buf<I>(rows, C);
  if (C == 3) out.flag = Buf<std::uint8_t>(rows, 0);
  out.att = Buf<bool>(rows, 0);
  out.low = Buf<double>(rows, 0);
  out.mu = Buf<double>(rows, 0);
  out.Mu = Buf<double>(rows, 0);
  std::int64_t j = 0;
  for (std::int64_t k = 0; k < t.rows; ++k) {
    const double mu = t.mu[k];
    const double low = t.att[k] ? mu : t.rho[k];
    if (!at_core(k) || !(low <= alpha_max)) continue;
    const I* v = t.v + C * k;
    if constexpr (C == 3) {
      const std::int64_t c = t.cell[2 * k];
      if (c < 0 || c >= t.T)
        throw std::invalid_argument("triangle_tetra: cell " + std::to_string(c) + " of row " +
                                    std::to_string(k) + " is not in [0, " +
                                    std::to_string(t.T) + ")");
      // (a, b, c, opposite) against the cell's row: the parity of a permutation between two
      // orderings of one set is the XOR of their inversion parities
      const I o = t.opp[2 * k];
      bool odd = odd_inversions(t.tet_v + 4 * c, 4) ^ odd_inversions(v, 3);
      for (int s = 0; s < 3; ++s) odd ^= v[s] > o;
      out.flag[std::size_t(j)] =
          std::uint8_t((odd ? 0u : 1u) | (t.tet_rho[c] == mu ? 2u : 0u));
    }
    for (int s = 0; s < C; ++s) out.v[std::size_t(C * j + s)] = v[s];
    out.lowest_in_core += core[v[0]];
    out.att[std::size_t(j)] = t.att[k];
    out.low[std::size_t(j)] = low;
    out.mu[std::size_t(j)] = mu > alpha_max ? inf : mu;
    out.Mu[std::size_t(j)] = (t.hull[k] || t.Mu[k] > alpha_max) ? inf : t.Mu[k];
    ++j;
  }
  const std::size_t kept = std::size_t(j);
  out.v.truncate(kept);
  if (C == 3) out.flag.truncate(kept);
  out.att.truncate(kept);
  out.low.truncate(kept);
  out.mu.truncate(kept);
  out.Mu.truncate(kept);
  return out;
}

}  // namespace as3d
