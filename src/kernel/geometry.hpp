// geometry.hpp -- the geometry of the alpha spectrum on double coordinates: circumradii
// (double, with long double and exact rational fallbacks for ill-conditioned simplices) and
// the exact `attached` predicates (a semi-static filter in front of CGAL's
// side_of_bounded_sphere).  Everything is computed locally: on differences to one vertex of
// the simplex, so a cloud translated far from the origin gets the radii of the same cloud at
// the origin (to the rounding of its coordinates).  No triangulation, no tables, no Python.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace as3d {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;

inline Point pt(const double* p) { return Point(p[0], p[1], p[2]); }

// Radii solved in long double / exactly (statistics of `timings`).
struct RadiusStats {
  std::int64_t extended = 0, exact = 0;
};

// ------------------------------------------------------------------------------------------
// Radii, in coordinates local to the simplex (its first vertex; a triangle's lowest input row).
//
// Double precision, except for ill-conditioned simplices, handled as the numpy core does
// (spectrum.py): slivers (|det| / (|u| |v| |w|) < 1e-2) and needles (|u x v| / (|u| |v|)
// < 1e-2) are solved again in extended precision (long double) from the same local
// coordinates; below 1e-6 (where long double loses digits too, and double may even get the
// sign of the volume wrong) the radius is computed in exact rational arithmetic.

constexpr double kIllConditioned = 1e-2;
constexpr double kExactBelow = 1e-6;

using EK = CGAL::Simple_cartesian<CGAL::Exact_rational>;

inline EK::Point_3 ept(const double* p) { return EK::Point_3(p[0], p[1], p[2]); }

template <class F>
F tet_radius_in(const double* p0, const double* p1, const double* p2, const double* p3,
                F* quality, F* det_out = nullptr) {
  const F ax = F(p1[0]) - F(p0[0]), ay = F(p1[1]) - F(p0[1]), az = F(p1[2]) - F(p0[2]);
  const F bx = F(p2[0]) - F(p0[0]), by = F(p2[1]) - F(p0[1]), bz = F(p2[2]) - F(p0[2]);
  const F cx = F(p3[0]) - F(p0[0]), cy = F(p3[1]) - F(p0[1]), cz = F(p3[2]) - F(p0[2]);
  const F a2 = ax * ax + ay * ay + az * az;
  const F b2 = bx * bx + by * by + bz * bz;
  const F c2 = cx * cx + cy * cy + cz * cz;
  // b x c, c x a, a x b
  const F bcx = by * cz - bz * cy, bcy = bz * cx - bx * cz, bcz = bx * cy - by * cx;
  const F cax = cy * az - cz * ay, cay = cz * ax - cx * az, caz = cx * ay - cy * ax;
  const F abx = ay * bz - az * by, aby = az * bx - ax * bz, abz = ax * by - ay * bx;
  const F det = ax * bcx + ay * bcy + az * bcz;  // 6 volume, > 0 in exact arithmetic
  const F nx = a2 * bcx + b2 * cax + c2 * abx;
  const F ny = a2 * bcy + b2 * cay + c2 * aby;
  const F nz = a2 * bcz + b2 * caz + c2 * abz;
  *quality = det / std::sqrt(a2 * b2 * c2);
  if (det_out != nullptr) *det_out = det;
  return std::sqrt(nx * nx + ny * ny + nz * nz) / (F(2) * det);
}

// `det6` (optional): six times the signed volume, in double from the same local coordinates
// (what numpy's signed_volumes6 computes with p0 as the first vertex).
inline double circumradius_tet(const double* p0, const double* p1, const double* p2,
                               const double* p3, RadiusStats& st, double* det6 = nullptr) {
  double q;
  const double r = tet_radius_in<double>(p0, p1, p2, p3, &q, det6);
  if (q >= kIllConditioned) return r;
  if (q >= kExactBelow) {
    long double ql;
    const long double rl = tet_radius_in<long double>(p0, p1, p2, p3, &ql);
    if (ql >= kExactBelow) {
      ++st.extended;
      return double(rl);
    }
  }
  ++st.exact;
  const EK::Point_3 a = ept(p0), b = ept(p1), c = ept(p2), d = ept(p3);
  return std::sqrt(CGAL::to_double(CGAL::squared_distance(CGAL::circumcenter(a, b, c, d), a)));
}

// R = |u| |v| |v - u| / (2 |u x v|) for the triangle (p0, p0 + u, p0 + v).
template <class F>
F tri_radius_in(const double* p0, const double* p1, const double* p2, F* quality) {
  const F ux = F(p1[0]) - F(p0[0]), uy = F(p1[1]) - F(p0[1]), uz = F(p1[2]) - F(p0[2]);
  const F vx = F(p2[0]) - F(p0[0]), vy = F(p2[1]) - F(p0[1]), vz = F(p2[2]) - F(p0[2]);
  const F nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  const F n2 = nx * nx + ny * ny + nz * nz;
  const F u2 = ux * ux + uy * uy + uz * uz, v2 = vx * vx + vy * vy + vz * vz;
  const F cx = vx - ux, cy = vy - uy, cz = vz - uz;
  const F c2 = cx * cx + cy * cy + cz * cz;
  *quality = std::sqrt(n2 / (u2 * v2));
  return F(0.5) * std::sqrt(u2 * v2 * c2 / n2);
}

inline double circumradius_ill_triangle(const double* p0, const double* p1, const double* p2,
                                        double quality, RadiusStats& st) {
  if (quality >= kExactBelow) {
    long double ql;
    const long double rl = tri_radius_in<long double>(p0, p1, p2, &ql);
    if (ql >= kExactBelow) {
      ++st.extended;
      return double(rl);
    }
  }
  ++st.exact;
  return std::sqrt(
      CGAL::to_double(EK::Compute_squared_radius_3()(ept(p0), ept(p1), ept(p2))));
}

inline double half_length(const double* p0, const double* p1) {
  const double x = p1[0] - p0[0], y = p1[1] - p0[1], z = p1[2] - p0[2];
  return 0.5 * std::sqrt(x * x + y * y + z * z);
}


// ------------------------------------------------------------------------------------------
// side_of_bounded_sphere, exact.  A semi-static filter first, CGAL when it cannot decide.
//
// Triangle (p, q, r), test point t; u = q - p, v = r - p, w = t - p, n = u x v.  With the
// circumcentre o = (|u|^2 (v x n) + |v|^2 (n x u)) / (2 |n|^2) (relative to p), t is strictly
// inside the sphere of centre o through p iff |w|^2 - 2 w.o < 0, i.e. iff
//     S = |w|^2 |n|^2 - |u|^2 w.(v x n) - |v|^2 w.(n x u) < 0.
// Evaluated in double, |fl(S) - S| <= gamma_k * A, where A is the same expression evaluated on
// absolute values with every subtraction turned into an addition and k (< 25 here, counting the
// rounding of the differences) is the number of rounded operations any monomial goes through
// (gamma_25 < 2.8e-15).  With M the largest |component| of u, v, w, A <= 108 M^6, so the error
// is below 3e-13 M^6: we decide only when |S| > 1e-12 M^6.  Under- and overflow: only when
// 1e-50 <= M <= 1e30; then M^6 and every intermediate are normal numbers or the absolute
// error of gradual underflow (< 2^-1074 per operation, times at most 32 M^5 from later
// products) stays far below 1e-12 M^6.  Anything else (and NaN) goes to CGAL.
//
// Edge (p, q), test point t: strictly inside the diametral sphere iff S = (p - t).(q - t) < 0;
// |fl(S) - S| <= gamma_5 * A with A = sum |products|; we decide when |S| > 1e-13 A and
// A in [1e-200, 1e200] (only additions follow the products, so underflow adds < 1e-322).

inline bool exact_attached_triangle(const double* p, const double* q, const double* r,
                                    const double* t) {
  return K().side_of_bounded_sphere_3_object()(pt(p), pt(q), pt(r), pt(t)) ==
         CGAL::ON_BOUNDED_SIDE;
}

inline bool exact_attached_edge(const double* p, const double* q, const double* t) {
  return K().side_of_bounded_sphere_3_object()(pt(p), pt(q), pt(t)) == CGAL::ON_BOUNDED_SIDE;
}

// The triangle part of the filter (and the circumradius) is computed once per triangle and
// shared by the tests of its one or two opposite vertices.
struct TriangleGeometry {
  const double *p, *q, *r;
  double ux, uy, uz, vx, vy, vz, muv;
  double n2, u2, v2, vnx, vny, vnz, nux, nuy, nuz;

  TriangleGeometry(const double* p_, const double* q_, const double* r_) : p(p_), q(q_), r(r_) {
    ux = q[0] - p[0], uy = q[1] - p[1], uz = q[2] - p[2];
    vx = r[0] - p[0], vy = r[1] - p[1], vz = r[2] - p[2];
    muv = std::max(std::max(std::max(std::fabs(ux), std::fabs(uy)), std::max(std::fabs(uz),
                                                                              std::fabs(vx))),
                   std::max(std::fabs(vy), std::fabs(vz)));
    const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    n2 = nx * nx + ny * ny + nz * nz;
    u2 = ux * ux + uy * uy + uz * uz;
    v2 = vx * vx + vy * vy + vz * vz;
    // v x n, n x u
    vnx = vy * nz - vz * ny, vny = vz * nx - vx * nz, vnz = vx * ny - vy * nx;
    nux = ny * uz - nz * uy, nuy = nz * ux - nx * uz, nuz = nx * uy - ny * ux;
  }

  // R = |u| |v| |v - u| / (2 |u x v|); needles again in higher precision.
  double circumradius(RadiusStats& st) const {
    const double cx = vx - ux, cy = vy - uy, cz = vz - uz;
    const double c2 = cx * cx + cy * cy + cz * cz;
    const double uv = u2 * v2;
    if (n2 >= (kIllConditioned * kIllConditioned) * uv) return 0.5 * std::sqrt(uv * c2 / n2);
    return circumradius_ill_triangle(p, q, r, std::sqrt(n2 / uv), st);
  }

  // 1 (strictly inside), 0 (not) or -1 (undecided: ask CGAL).
  int filter(const double* t) const {
    const double wx = t[0] - p[0], wy = t[1] - p[1], wz = t[2] - p[2];
    const double m =
        std::max(muv, std::max(std::max(std::fabs(wx), std::fabs(wy)), std::fabs(wz)));
    if (!(m >= 1e-50 && m <= 1e30)) return -1;  // also catches NaN
    const double w2 = wx * wx + wy * wy + wz * wz;
    const double wvn = wx * vnx + wy * vny + wz * vnz;
    const double wnu = wx * nux + wy * nuy + wz * nuz;
    const double S = w2 * n2 - u2 * wvn - v2 * wnu;
    const double m2 = m * m;
    const double eps = 1e-12 * (m2 * m2 * m2);
    if (S < -eps) return 1;
    if (S > eps) return 0;
    return -1;
  }

  bool attached(const double* t, std::int64_t& n_exact) const {
    const int f = filter(t);
    if (f >= 0) return f == 1;
    ++n_exact;
    return exact_attached_triangle(p, q, r, t);
  }
};

// Edge (p, q), test point t (see above).
inline int filter_attached_edge(const double* p, const double* q, const double* t) {
  const double ax = p[0] - t[0], ay = p[1] - t[1], az = p[2] - t[2];
  const double bx = q[0] - t[0], by = q[1] - t[1], bz = q[2] - t[2];
  const double xx = ax * bx, yy = ay * by, zz = az * bz;
  const double S = xx + yy + zz;
  const double A = std::fabs(xx) + std::fabs(yy) + std::fabs(zz);
  if (!(A >= 1e-200 && A <= 1e200)) return -1;
  const double eps = 1e-13 * A;
  if (S < -eps) return 1;
  if (S > eps) return 0;
  return -1;
}

inline bool attached_edge(const double* p, const double* q, const double* t,
                          std::int64_t& n_exact) {
  const int f = filter_attached_edge(p, q, t);
  if (f >= 0) return f == 1;
  ++n_exact;
  return exact_attached_edge(p, q, t);
}

}  // namespace as3d
