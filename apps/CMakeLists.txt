# Thin command-line tools; each main.cpp parses options into a config struct and
# calls the libraries.
add_executable(rttree_reduce rttree_reduce/main.cpp)
target_link_libraries(rttree_reduce PRIVATE bsdf::reduce CLI11::CLI11)

# genbsdf: the photon sampler and the complete generator (issue 5).
if(FASTBSDF_BUILD_LIBGEN)
  add_executable(genbsdf genbsdf/main.cpp)
  target_link_libraries(genbsdf PRIVATE bsdf::gen)
  if(FASTBSDF_HAVE_MPI)
    target_link_libraries(genbsdf PRIVATE bsdf_gen_mpi)
    target_compile_definitions(genbsdf PRIVATE FASTBSDF_MPI=1)
  endif()
endif()

# genblinds: venetian blind models as MGF or OBJ (issue 4).
if(FASTBSDF_BUILD_LIBGEN)
  add_executable(genblinds genblinds/main.cpp)
  target_link_libraries(genblinds PRIVATE bsdf::gen CLI11::CLI11)
  add_executable(sceneinfo sceneinfo/main.cpp)
  target_link_libraries(sceneinfo PRIVATE bsdf::gen CLI11::CLI11)
endif()

# BSDF documents: report, query and Klems resampling (issue 3).
add_executable(checkbsdf checkbsdf/main.cpp)
target_link_libraries(checkbsdf PRIVATE bsdf::reduce CLI11::CLI11)
add_executable(bsdfquery bsdfquery/main.cpp)
target_link_libraries(bsdfquery PRIVATE bsdf::reduce CLI11::CLI11)
add_executable(bsdf2klems bsdf2klems/main.cpp)
target_link_libraries(bsdf2klems PRIVATE bsdf::reduce CLI11::CLI11)
if(NOT FASTBSDF_SANITIZE)  # a benchmark, not tested
  add_executable(bench_bsdf bench_bsdf/main.cpp)  # run by scripts/bench-bsdf
  target_link_libraries(bench_bsdf PRIVATE bsdf::reduce CLI11::CLI11)
endif()

# pkgbsdf: proxy scenes, geometry extraction and packaging (issue 6).
if(FASTBSDF_BUILD_LIBGEN)
  add_executable(pkgbsdf pkgbsdf/main.cpp)
  target_link_libraries(pkgbsdf PRIVATE bsdf::gen CLI11::CLI11)
endif()

# bsdfplot: pictures of a BSDF XML file with Cairo. The drawing code is a
# library of its own so that tests/apps can test the projection and the colour
# map and decode the pictures with the same geometry.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET GLOBAL cairo)
add_library(bsdfplot_parts STATIC
  bsdfplot/canvas.cpp
  bsdfplot/colormap.cpp
  bsdfplot/directional.cpp
  bsdfplot/layout.cpp
  bsdfplot/options.cpp
  bsdfplot/plot.cpp
  bsdfplot/projection.cpp
  bsdfplot/slice.cpp
)
target_include_directories(bsdfplot_parts PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bsdfplot_parts PUBLIC bsdf::reduce PkgConfig::CAIRO)
add_executable(bsdfplot bsdfplot/main.cpp)
target_link_libraries(bsdfplot PRIVATE bsdfplot_parts)

# The Python package (issue 21). Not with the sanitizers: a module built with
# ASan cannot be loaded into an uninstrumented interpreter.
if(FASTBSDF_BUILD_LIBGEN AND NOT FASTBSDF_SANITIZE)
  add_subdirectory(python)
endif()
