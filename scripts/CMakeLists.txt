# Helpers for the benchmarks and the demo (not installed tools).
add_executable(make_peaked_grid src/make_peaked_grid.cpp)
add_executable(run_measured src/run_measured.cpp)
add_executable(check_grid_format src/check_grid_format.cpp)
target_link_libraries(check_grid_format PRIVATE bsdf::reduce)

# genbsdf benchmark helper (issue 5).
if(FASTBSDF_BUILD_LIBGEN)
  add_executable(embree_throughput src/embree_throughput.cpp)
  target_link_libraries(embree_throughput PRIVATE bsdf::gen)
  add_executable(embree_leak src/embree_leak.cpp)
  target_link_libraries(embree_leak PRIVATE bsdf::gen)
  add_executable(klems_rms src/klems_rms.cpp)
  target_link_libraries(klems_rms PRIVATE bsdf::reduce)
  add_executable(klems_totals src/klems_totals.cpp)
  target_link_libraries(klems_totals PRIVATE bsdf::reduce)
endif()

# Noise metrics of BSDF files for scripts/bench-noise (issue 11).
add_executable(noise_metrics src/noise_metrics.cpp src/noise_metrics_core.cpp)
target_link_libraries(noise_metrics PRIVATE bsdf::reduce)
