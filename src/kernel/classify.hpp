// classify.hpp -- the states of triangles or edges at one alpha in one pass (tables.py's
// classify_faces, Edelsbrunner & Muecke 1994, Table I): SINGULAR if unattached and
// rho < alpha; REGULAR if mu < alpha; INTERIOR if not on the hull and alpha > Mu; else
// EXTERIOR (each rule overriding the one before, as the numpy masks do).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <cstdint>

namespace as3d {

// In the alpha-complex at alpha (state not EXTERIOR): entry alpha (rho if unattached, else mu)
// below alpha.
inline bool in_complex(bool attached, double rho, double mu, double alpha) {
  return mu < alpha || (rho < alpha && !attached);
}

inline void classify_faces(const bool* on_hull, const bool* attached, const double* rho,
                           const double* mu, const double* Mu, std::int64_t m, double alpha,
                           std::uint8_t* state) {
  for (std::int64_t i = 0; i < m; ++i) {
    std::uint8_t s = 0;
    if (!attached[i] && rho[i] < alpha) s = 1;
    if (mu[i] < alpha) s = 2;
    if (!on_hull[i] && alpha > Mu[i]) s = 3;
    state[i] = s;
  }
}

}  // namespace as3d
