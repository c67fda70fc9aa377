cmake_minimum_required(VERSION 3.20)
project(fastbsdf VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the tools are benchmarked and used for production runs.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The libraries also go into the Python module (a shared object).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FASTBSDF_BUILD_TESTS "Build the doctest suites" ON)
option(FASTBSDF_BUILD_LIBGEN "Build libgen and the tools that trace geometry" ON)
# scripts/test --sanitize: every target with AddressSanitizer and
# UndefinedBehaviorSanitizer (a UB report is fatal, as an ASan one is).
option(FASTBSDF_SANITIZE "Build with -fsanitize=address,undefined" OFF)
# scripts/fuzz: the libraries instrumented for libFuzzer (clang), and the fuzz
# targets of tests/fuzz only.
option(FASTBSDF_FUZZ "Build the libFuzzer targets (clang)" OFF)
# genbsdf over MPI ranks (issue 22), when MPI is found. A sanitizer build leaves
# it out: Open MPI's own allocations are reported as leaks at exit. The
# scheduler itself is tested in both builds with threads as ranks.
option(FASTBSDF_MPI "Build genbsdf's MPI ranks when MPI is found" ON)

find_package(TBB REQUIRED)
find_package(LibXml2 REQUIRED)
find_package(CLI11 REQUIRED)
if(FASTBSDF_BUILD_LIBGEN)
  find_package(embree 3 REQUIRED)
  find_package(OpenMesh REQUIRED)
  if(FASTBSDF_MPI AND NOT FASTBSDF_SANITIZE AND NOT FASTBSDF_FUZZ)
    set(MPI_CXX_SKIP_MPICXX ON)  # the C API, from C++ (no MPI C++ bindings)
    find_package(MPI COMPONENTS CXX)
  endif()
endif()
set(FASTBSDF_HAVE_MPI OFF)
if(MPI_CXX_FOUND)
  set(FASTBSDF_HAVE_MPI ON)
endif()

add_compile_options($<$<CXX_COMPILER_ID:GNU,Clang>:-Wall$<SEMICOLON>-Wextra$<SEMICOLON>-Wno-unused-parameter>)
# Math functions need not set errno (nothing here reads it after them): GCC then
# inlines sqrt without its error branch. About 1 % of a Klems run, output identical.
add_compile_options($<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
# GCC 12 warns of std::string copies it cannot bound (a known false positive).
add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)

if(FASTBSDF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FASTBSDF_FUZZ needs clang (CXX=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
elseif(FASTBSDF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # GCC 12 with ASan reports std::regex internals "maybe uninitialized" (a known
  # false positive in libstdc++'s headers).
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  # -O1 -g1 and asserts on: half the compile time of -O2 -g, line numbers in reports.
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1")
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/stages.cmake)
# The stages of each library, in order (libreduce/CMakeLists.txt, libgen/CMakeLists.txt).
set(FASTBSDF_REDUCE_STAGES core basis tree xml bsdf)
set(FASTBSDF_GEN_STAGES scene io trace generate package job mpi)
add_subdirectory(libreduce)
if(FASTBSDF_BUILD_LIBGEN)
  add_subdirectory(libgen)
endif()
if(FASTBSDF_FUZZ)
  set(FASTBSDF_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(apps)
# The benchmarks' helpers are not tested: a sanitizer build leaves them out.
if(NOT FASTBSDF_SANITIZE)
  add_subdirectory(scripts)
endif()
include(cmake/install.cmake)

if(FASTBSDF_BUILD_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
