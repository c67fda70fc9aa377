# The fuzz targets (fuzz_targets.h). The functions are built into every build,
# for the regression test of kept findings; the libFuzzer executables only with
# FASTBSDF_FUZZ=ON and clang (scripts/fuzz makes that build in build-fuzz/).
add_library(fastbsdf_fuzz_targets STATIC fuzz_targets.cpp)
target_link_libraries(fastbsdf_fuzz_targets PUBLIC bsdf::gen bsdf::reduce)

if(NOT FASTBSDF_FUZZ)
  add_executable(test_fuzz_regressions regression_test.cpp)
  target_link_libraries(test_fuzz_regressions PRIVATE fastbsdf_fuzz_targets doctest::doctest)
  target_compile_definitions(test_fuzz_regressions PRIVATE FASTBSDF_TEST_DATA="${FASTBSDF_TEST_DATA}")
  add_test(NAME fuzz_regressions COMMAND test_fuzz_regressions)
else()
  foreach(t mgf radiance obj xml grid)
    add_executable(fuzz_${t} fuzz_entry.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE FASTBSDF_FUZZ_TARGET=fuzz_${t})
    target_link_libraries(fuzz_${t} PRIVATE fastbsdf_fuzz_targets)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
