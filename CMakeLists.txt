cmake_minimum_required(VERSION 3.18...3.31)
project(alphashape3d_plugins_kernel LANGUAGES CXX)

# The compiled kernel needs CGAL, GMP, MPFR and Boost (Debian: libcgal-dev libgmp-dev
# libmpfr-dev libboost-dev). Without them the build STOPS with a message saying how to get
# them, because pip hides CMake warnings and a user would not learn that the exact, faster
# backend is missing. A pure-Python install (scipy backend only) is an explicit choice:
#   pip install . -Ccmake.define.ASH3D_KERNEL=OFF
option(ASH3D_KERNEL "Build the compiled CGAL kernel (OFF: pure Python, scipy backend only)" ON)
if(NOT ASH3D_KERNEL)
  message(STATUS "ASH3D_KERNEL=OFF: building without the compiled kernel (scipy backend only)")
  return()
endif()

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)
find_path(CGAL_INCLUDE_DIR CGAL/Delaunay_triangulation_3.h)
find_library(GMP_LIBRARY gmp)
find_library(MPFR_LIBRARY mpfr)

if(NOT EXISTS "${CGAL_INCLUDE_DIR}/CGAL/Delaunay_triangulation_3.h" OR NOT GMP_LIBRARY
   OR NOT MPFR_LIBRARY)
  message(FATAL_ERROR
    "alphashape3d-plugins: CGAL, GMP or MPFR not found, so the compiled kernel (exact "
    "predicates, the fast backend) cannot be built.\n"
    "  Install them, then build again:\n"
    "    Debian/Ubuntu: sudo apt-get install libcgal-dev libgmp-dev libmpfr-dev libboost-dev\n"
    "    conda:         conda install -c conda-forge cgal-cpp\n"
    "    macOS:         brew install cgal\n"
    "  Or install without the kernel (pure Python, scipy backend only):\n"
    "    pip install alphashape3d-plugins -Ccmake.define.ASH3D_KERNEL=OFF\n"
    "  (found: CGAL headers '${CGAL_INCLUDE_DIR}', GMP '${GMP_LIBRARY}', MPFR '${MPFR_LIBRARY}')")
endif()

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Sources in src/kernel/ (a folder whose name is not the module's, so that
# `import alphashape3d_plugins._kernel` never finds a namespace package): the geometry,
# table passes and point location in headers, the Python bindings in bindings.cpp.
set(KERNEL_HEADERS src/kernel/arena.hpp src/kernel/buffer.hpp src/kernel/classify.hpp src/kernel/geometry.hpp
                   src/kernel/graph.hpp src/kernel/locate.hpp src/kernel/manifold.hpp
                   src/kernel/tables.hpp src/kernel/tile.hpp src/kernel/timing.hpp)
# NOMINSIZE: nanobind would otherwise build the module with -Os, which costs ~2x here.
nanobind_add_module(_kernel NB_STATIC NOMINSIZE src/kernel/bindings.cpp ${KERNEL_HEADERS})
target_compile_features(_kernel PRIVATE cxx_std_17)
# CGAL's triangulation keeps thread_local scratch maps (64 KiB of TLS, too much for the static
# TLS block of a dlopen'ed module): with TLS descriptors each access is a short inline path
# instead of a __tls_get_addr call (6% of the instructions of a sequential run otherwise).
if(NB_HAS_MTLS_GNU2)
  target_compile_options(_kernel PRIVATE -mtls-dialect=gnu2)
endif()
target_include_directories(_kernel PRIVATE ${CGAL_INCLUDE_DIR})
target_compile_definitions(_kernel PRIVATE NDEBUG CGAL_DISABLE_ROUNDING_MATH_CHECK)
target_link_libraries(_kernel PRIVATE ${GMP_LIBRARY} ${MPFR_LIBRARY})

find_library(TBB_LIBRARY tbb)
find_library(TBBMALLOC_LIBRARY tbbmalloc)
find_path(TBB_INCLUDE_DIR tbb/parallel_for.h)
if(TBB_LIBRARY AND TBBMALLOC_LIBRARY AND TBB_INCLUDE_DIR)
  target_compile_definitions(_kernel PRIVATE CGAL_LINKED_WITH_TBB)
  target_link_libraries(_kernel PRIVATE ${TBB_LIBRARY} ${TBBMALLOC_LIBRARY})
endif()

install(TARGETS _kernel LIBRARY DESTINATION alphashape3d_plugins)

# The typing stub, generated from the built module (nanobind.stubgen) and installed beside it.
# A copy is committed as alphashape3d_plugins/_kernel.pyi for mypy on a source tree; the
# test suite checks that the two agree (tests/test_kernel.py).
nanobind_add_stub(_kernel_stub
  MODULE _kernel
  OUTPUT _kernel.pyi
  PYTHON_PATH $<TARGET_FILE_DIR:_kernel>
  DEPENDS _kernel)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_kernel.pyi DESTINATION alphashape3d_plugins)
