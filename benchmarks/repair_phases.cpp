// repair_phases.cpp -- wall seconds per phase of the kernel's manifold repair
// (_kernel.manifold_repair, src/kernel/manifold.hpp), outside Python: the REPAIR_TICK hooks of
// manifold.hpp print the time since the previous one.  Built and run by repair_phases.py on the
// inputs it dumps (faces and face_cell int64, cells and neighbours int32, solid bool).
//
// SPDX-License-Identifier: GPL-3.0-or-later
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
static double last = 0;
#define REPAIR_TICK(name)                                   \
  do {                                                      \
    const double t_ = now();                                \
    std::printf("  %-24s %.3f s\n", name, t_ - last);       \
    last = t_;                                              \
  } while (0)
#include "manifold.hpp"

template <class T>
std::vector<T> load(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    std::exit(2);
  }
  const std::size_t n = std::size_t(f.tellg()) / sizeof(T);
  f.seekg(0);
  std::vector<T> v(n);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(n * sizeof(T)));
  return v;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: repair_phases PREFIX [REPEATS]\n");
    return 2;
  }
  const std::string p = argv[1];
  const auto faces = load<std::int64_t>(p + ".faces.bin");
  const auto cell = load<std::int64_t>(p + ".cell.bin");
  const auto cells = load<std::int32_t>(p + ".cells.bin");
  const auto nb = load<std::int32_t>(p + ".nb.bin");
  const auto solid = load<std::uint8_t>(p + ".solid.bin");
  const std::int64_t nf = std::int64_t(faces.size() / 3), nt = std::int64_t(cells.size() / 4);
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  for (int r = 0; r < repeats; ++r) {
    const double t0 = now();
    last = t0;
    as3d::Buf<std::int64_t> new_faces(std::size_t(nf), 3);
    std::vector<std::int64_t> vertex;
    std::int64_t rounds = 0, left = 0;
    as3d::Buf<std::int8_t> local(std::size_t(nf), 0);
    as3d::Buf<std::int32_t> first(std::size_t(nt), 0), chain(std::size_t(nf), 0);
    const as3d::repair::Faces<std::int32_t, std::int64_t> fc(
        faces.data(), cell.data(), nf, cells.data(), nb.data(), nt,
        reinterpret_cast<const bool*>(solid.data()), local.data(), first.data(), chain.data());
    REPAIR_TICK("face lists");
    const bool ok = as3d::repair::repair_mesh(fc, new_faces.data(), vertex, rounds, left);
    std::printf("total %.3f s: ok %d, %lld rounds, %lld edges left, %zu vertex copies\n",
                now() - t0, int(ok), static_cast<long long>(rounds),
                static_cast<long long>(left), vertex.size());
  }
  return 0;
}
