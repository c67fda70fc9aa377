# One doctest executable per library, plus end-to-end runs of the real tools.
# Tests mirror source files one to one.
set(FASTBSDF_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
get_filename_component(FASTBSDF_SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

add_executable(test_libreduce libreduce/main.cpp)
# Mirrors libreduce's stages (libreduce/CMakeLists.txt).
# core/
target_sources(test_libreduce PRIVATE
  libreduce/core/output_file_test.cpp
  libreduce/core/keyword_test.cpp
)
# basis/
target_sources(test_libreduce PRIVATE
  libreduce/basis/hilbert_test.cpp
  libreduce/basis/klems_basis_test.cpp
  libreduce/basis/klems_patch_table_test.cpp
  libreduce/basis/shirley_chiu_test.cpp
  libreduce/basis/tensor_coords_test.cpp
  libreduce/basis/vec_test.cpp
)
# tree/
target_sources(test_libreduce PRIVATE
  libreduce/tree/grid_test.cpp
  libreduce/tree/tensor_tree_test.cpp
  libreduce/tree/noise_reduce_test.cpp
  libreduce/tree/noise_reduce_penalty_test.cpp
  libreduce/tree/noise_reduce_tree_test.cpp
  libreduce/tree/tree_text_test.cpp
  libreduce/tree/zero_fill_test.cpp
)
# xml/
target_sources(test_libreduce PRIVATE
  libreduce/xml/bsdf_document_test.cpp
  libreduce/xml/xml_reader_test.cpp
  libreduce/xml/xml_writer_test.cpp
)
# bsdf/
target_sources(test_libreduce PRIVATE
  libreduce/bsdf/bsdf_test.cpp
  libreduce/bsdf/bsdf_sampling_test.cpp
  libreduce/bsdf/bsdf_to_klems_test.cpp
  libreduce/bsdf/radiance_perturbation_test.cpp
  libreduce/bsdf/reciprocity_test.cpp
)
target_link_libraries(test_libreduce PRIVATE bsdf::reduce doctest::doctest)
target_include_directories(test_libreduce PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/libreduce)  # shared test helpers
target_compile_definitions(test_libreduce PRIVATE
  FASTBSDF_TEST_DATA="${FASTBSDF_TEST_DATA}" FASTBSDF_SHARED_DATA="${FASTBSDF_SHARED_DATA}")
add_test(NAME libreduce COMMAND test_libreduce)

if(FASTBSDF_BUILD_LIBGEN)
  add_executable(test_libgen libgen/main.cpp)
  # Mirrors libgen's stages (libgen/CMakeLists.txt); models_test.cpp checks the
  # bundled models (models/) through all of them.
  target_sources(test_libgen PRIVATE libgen/models_test.cpp)
  # scene/
  target_sources(test_libgen PRIVATE
    libgen/scene/blinds_test.cpp
    libgen/scene/colour_test.cpp
    libgen/scene/geometry_checks_test.cpp
    libgen/scene/material_test.cpp
    libgen/scene/polygon_test.cpp
    libgen/scene/scene_test.cpp
    libgen/scene/tessellate_test.cpp
    libgen/scene/xform_test.cpp
  )
  # io/
  target_sources(test_libgen PRIVATE
    libgen/io/mesh_reader_test.cpp
    libgen/io/mgf_reader_test.cpp
    libgen/io/mgf_writer_test.cpp
    libgen/io/obj_reader_test.cpp
    libgen/io/radiance_reader_test.cpp
    libgen/io/radiance_bsdf_material_test.cpp
    libgen/io/radiance_genblinds_test.cpp
    libgen/io/radiance_writer_test.cpp
  )
  # trace/
  target_sources(test_libgen PRIVATE
    libgen/trace/embree_scene_test.cpp
    libgen/trace/incident_test.cpp
    libgen/trace/leak_probe_test.cpp
    libgen/trace/photon_tracer_test.cpp
    libgen/trace/rng_test.cpp
    libgen/trace/unbiased_test.cpp
  )
  # generate/
  target_sources(test_libgen PRIVATE
    libgen/generate/bsdf_output_test.cpp
    libgen/generate/checkpoint_test.cpp
    libgen/generate/distributed_test.cpp
    libgen/generate/error_estimate_test.cpp
    libgen/generate/generator_test.cpp
  )
  # package/
  target_sources(test_libgen PRIVATE
    libgen/package/pkgbsdf_test.cpp
  )
  target_link_libraries(test_libgen PRIVATE bsdf::gen doctest::doctest)
  target_include_directories(test_libgen PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/libgen)  # shared test helpers
  target_compile_definitions(test_libgen PRIVATE
    FASTBSDF_TEST_DATA="${FASTBSDF_TEST_DATA}" FASTBSDF_SHARED_DATA="${FASTBSDF_SHARED_DATA}"
    FASTBSDF_MODELS="${PROJECT_SOURCE_DIR}/models")
  add_test(NAME libgen COMMAND test_libgen)
  set_tests_properties(libgen PROPERTIES COST 60)
endif()

# End-to-end: runs the executables in build/bin as a user would.
add_executable(test_apps apps/main.cpp)
target_sources(test_apps PRIVATE
  apps/rttree_reduce_test.cpp
  apps/checkbsdf_test.cpp
  apps/bsdfquery_test.cpp
  apps/bsdf2klems_test.cpp
)
target_link_libraries(test_apps PRIVATE bsdf::reduce doctest::doctest)
target_compile_definitions(test_apps PRIVATE
  FASTBSDF_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  FASTBSDF_TEST_DATA="${FASTBSDF_TEST_DATA}" FASTBSDF_SHARED_DATA="${FASTBSDF_SHARED_DATA}"
  FASTBSDF_MODELS="${PROJECT_SOURCE_DIR}/models")
# genbsdf end to end (issue 5).
if(FASTBSDF_BUILD_LIBGEN)
  target_sources(test_apps PRIVATE apps/genbsdf_test.cpp apps/genbsdf_zeros_test.cpp apps/genbsdf_cli_test.cpp
                             apps/genbsdf_bsdf_layer_test.cpp apps/genbsdf_window_metadata_test.cpp
                             apps/genbsdf_parts_test.cpp)
  target_sources(test_apps PRIVATE apps/genbsdf_target_test.cpp apps/genbsdf_resume_test.cpp
                                   apps/genbsdf_band_test.cpp apps/genbsdf_radiance_test.cpp)
  add_dependencies(test_apps genbsdf)
endif()
# Scene input tools end to end (issue 4).
if(FASTBSDF_BUILD_LIBGEN)
  target_sources(test_apps PRIVATE apps/genblinds_test.cpp apps/genbsdf_jobs_test.cpp)
  add_dependencies(test_apps genblinds sceneinfo)
endif()
# pkgbsdf end to end (issue 6).
if(FASTBSDF_BUILD_LIBGEN)
  target_sources(test_apps PRIVATE apps/pkgbsdf_test.cpp)
  add_dependencies(test_apps pkgbsdf)
endif()
# The output policy of every writing tool (issue 26).
if(FASTBSDF_BUILD_LIBGEN)
  target_sources(test_apps PRIVATE apps/output_policy_test.cpp)
  add_dependencies(test_apps genbsdf genblinds sceneinfo pkgbsdf bsdf2klems bsdfplot)
endif()
# bsdfplot end to end, and its projection and colour map; the PNGs are decoded
# with Cairo.
target_sources(test_apps PRIVATE apps/bsdfplot_test.cpp apps/bsdfplot_projection_test.cpp)
target_link_libraries(test_apps PRIVATE bsdfplot_parts)
add_dependencies(test_apps bsdfplot)
# Three CTest entries of about equal time (Release 25 / 10 / 15 s, under ASan
# about 4x), so that `ctest -j 2` keeps both of CI's cores busy; together they
# run every test case once.
add_test(NAME apps COMMAND test_apps --test-case-exclude=genbsdf*)
add_test(NAME apps_genbsdf COMMAND test_apps --test-case=genbsdf* --test-case-exclude=*issue*)
add_test(NAME apps_genbsdf_issues COMMAND test_apps --test-case=genbsdf*issue*)
# The longest first, on a clean build too (CTest has no timings of its own yet).
set_tests_properties(apps_genbsdf PROPERTIES COST 100)
set_tests_properties(apps PROPERTIES COST 60)
set_tests_properties(apps_genbsdf_issues PROPERTIES COST 40)

# The stage order of libgen and libreduce, and that the check catches a wrong include.
string(REPLACE ";" "," gen_stages "${FASTBSDF_GEN_STAGES}")
string(REPLACE ";" "," reduce_stages "${FASTBSDF_REDUCE_STAGES}")
add_test(NAME stage_order COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DGEN_STAGES=${gen_stages}
         -DREDUCE_STAGES=${reduce_stages} -P ${CMAKE_CURRENT_SOURCE_DIR}/stage_order_test.cmake)

# The fuzz targets' kept findings, replayed (tests/fuzz, scripts/fuzz).
if(FASTBSDF_BUILD_LIBGEN)
  add_subdirectory(fuzz)
endif()

# genbsdf over MPI ranks (issue 22): byte identity over 1-3 ranks (and over TCP),
# a target run, bands, a killed rank resumed, a farm with a bad line.
if(FASTBSDF_HAVE_MPI)
  find_program(FASTBSDF_MPIRUN mpirun)
  if(FASTBSDF_MPIRUN)
    add_test(NAME mpi COMMAND ${PROJECT_SOURCE_DIR}/tests/mpi/mpi_test.sh $<TARGET_FILE:genbsdf> ${PROJECT_SOURCE_DIR}/models)
    set_tests_properties(mpi PROPERTIES COST 30)
  endif()
endif()

# The installation: tools, man pages and Radiance's names, and a frads-style
# genBSDF call through them (issue 21).
add_test(NAME install COMMAND ${PROJECT_SOURCE_DIR}/tests/install/install_test.sh ${CMAKE_BINARY_DIR})

# The Python package's tests (issue 21), with the build's module and tools.
if(TARGET _fastbsdf)
  add_test(NAME python COMMAND ${FASTBSDF_PYTHON} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python PROPERTIES ENVIRONMENT
    "PYTHONPATH=${FASTBSDF_PYTHON_DIR};FASTBSDF_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PYTHONDONTWRITEBYTECODE=1")
endif()
