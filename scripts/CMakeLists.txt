# Helpers for the benchmarks and the demo (not installed tools).
add_executable(make_peaked_grid src/make_peaked_grid.cpp)
add_executable(run_measured src/run_measured.cpp)
