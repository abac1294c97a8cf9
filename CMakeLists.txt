cmake_minimum_required(VERSION 3.25)
project(spam VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Smooth Particle Applied Mechanics and molecular dynamics on one particle engine")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPLUSPLUS REQUIRED IMPORTED_TARGET tomlplusplus>=3.3)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOCore IOXML IOXMLParser)
find_package(CGAL 5.5 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS unit_test_framework)
# MPI (Debian's OpenMPI) where it is installed: spam-run under mpirun then decomposes the domain
# (core/domain.hpp); without it spam-run runs in one process only.
find_package(MPI COMPONENTS CXX)

# AddressSanitizer + UndefinedBehaviorSanitizer for every target (the "sanitize" preset).
option(SPAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(SPAM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer harnesses (clang only, the "fuzz" preset): every target is instrumented for the
# fuzzer and the sanitizers, and tests/fuzz/ is built.
option(SPAM_FUZZ "Build the libFuzzer harnesses (needs clang)" OFF)
if(SPAM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for every target of the project.
add_library(spam_warnings INTERFACE)
# -Wno-psabi: the pair loops' four-lane vectors (core/simd.hpp) pass only into inlined functions,
# so GCC's note that a 32-byte vector argument changes the ABI without AVX does not apply.
target_compile_options(spam_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wno-psabi)

add_subdirectory(core)
add_subdirectory(md)
add_subdirectory(boundaries)
add_subdirectory(spam)
add_subdirectory(materials)
add_subdirectory(app)
add_subdirectory(reference)

if(SPAM_FUZZ)
  add_executable(fuzz_case_loader tests/fuzz/fuzz_case_loader.cpp)
  target_link_libraries(fuzz_case_loader PRIVATE spam_app)
  target_link_options(fuzz_case_loader PRIVATE -fsanitize=fuzzer)
  add_executable(fuzz_checkpoint tests/fuzz/fuzz_checkpoint.cpp)
  target_link_libraries(fuzz_checkpoint PRIVATE spam_app)
  target_link_options(fuzz_checkpoint PRIVATE -fsanitize=fuzzer)
  # The particle-file readers alone, with what they link (VTK, fmt), not the whole loader.
  add_executable(fuzz_particle_files tests/fuzz/fuzz_particle_files.cpp app/src/particle_files.cpp)
  target_link_libraries(fuzz_particle_files PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOCore VTK::IOXML VTK::IOXMLParser fmt::fmt)
  target_link_options(fuzz_particle_files PRIVATE -fsanitize=fuzzer)
  # The mesh regions alone, with CGAL's readers behind them.
  add_executable(fuzz_mesh tests/fuzz/fuzz_mesh.cpp app/src/mesh_region.cpp)
  target_link_libraries(fuzz_mesh PRIVATE spam_core CGAL::CGAL fmt::fmt)
  target_link_options(fuzz_mesh PRIVATE -fsanitize=fuzzer)
endif()

# Google Benchmark micro-benchmarks (benchmarks/README.md), when the library is there (not
# under the sanitizers or the fuzzer, where timings mean nothing).
find_package(benchmark QUIET)
if(benchmark_FOUND AND NOT SPAM_FUZZ AND NOT SPAM_SANITIZE)
  add_executable(bench_engine benchmarks/bench_engine.cpp)
  target_link_libraries(bench_engine PRIVATE spam_app benchmark::benchmark spam_warnings)
endif()

option(SPAM_TESTS "Build the test suites" ON)
if(SPAM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
