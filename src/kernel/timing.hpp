// timing.hpp -- wall / CPU seconds and peak RSS per phase of `spectrum(..., timings=True)`.
// Kept apart from the geometry: nothing here changes a result.
//
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include <chrono>
#include <ctime>

#if defined(__unix__)
#include <sys/resource.h>
#endif

namespace as3d {

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// CPU seconds of the whole process (all threads): with another load on the machine, wall
// time alone says little about the work done.
inline double cpu_now() {
#if defined(CLOCK_PROCESS_CPUTIME_ID)
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
#else
  return 0.0;
#endif
}

enum Phase { kTriangulation, kTetrahedra, kTriangles, kEdges, kPhases };
constexpr const char* kPhaseNames[kPhases] = {"triangulation", "tetrahedra", "triangles",
                                              "edges"};

// Peak resident set of the process so far, MiB (Linux: ru_maxrss is in KiB).
inline double peak_rss_mib() {
#if defined(__unix__)
  rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;
#else
  return 0.0;
#endif
}

// Accumulates wall and CPU seconds into one phase from construction to stop(), and notes
// the peak resident set at the end.
struct PhaseTimer {
  double *wall, *cpu, *peak;
  double w0, c0;
  PhaseTimer(double* wall_, double* cpu_, double* peak_)
      : wall(wall_), cpu(cpu_), peak(peak_), w0(now()), c0(cpu_now()) {}
  void stop() {
    *wall += now() - w0;
    *cpu += cpu_now() - c0;
    *peak = peak_rss_mib();
  }
};

struct PhaseTimes {
  double wall[kPhases] = {0, 0, 0, 0}, cpu[kPhases] = {0, 0, 0, 0}, peak[kPhases] = {0, 0, 0, 0};
  PhaseTimer timer(Phase p) { return PhaseTimer(&wall[p], &cpu[p], &peak[p]); }
};

}  // namespace as3d
