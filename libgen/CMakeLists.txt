# libgen: geometry to grids. Its stages, in order, each a library that links only
# the ones before it and libreduce (ARCHITECTURE.md):
#   scene     the Scene: faces, triangles, materials as parsed, colour, polygons,
#             tessellation, transforms, device checks, blinds
#   io        scene readers (MGF, Radiance, OBJ+MTL, meshes) and writers
#   trace     the Embree scene, incident directions, the random numbers, the
#             photon tracer
#   generate  the generator, its tallies, their checkpoints, their conversion to BSDF blocks
#   package   pkgbsdf: proxy scenes and packaged geometry
#   job       one genbsdf run from its options (the tool and the Python package)
#   mpi       the MPI transport of a run over ranks (only when MPI is found)
fastbsdf_stage_check(check_gen_stages ${CMAKE_CURRENT_SOURCE_DIR} libgen ${FASTBSDF_GEN_STAGES})

add_library(bsdf_gen_scene STATIC
  src/scene/blinds.cpp
  src/scene/colour.cpp
  src/scene/geometry_checks.cpp
  src/scene/material.cpp
  src/scene/bsdf_layer.cpp
  src/scene/material_bsdf.cpp
  src/scene/polygon.cpp
  src/scene/scene.cpp
  src/scene/tessellate.cpp
  src/scene/xform.cpp
)
target_include_directories(bsdf_gen_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(bsdf_gen_scene PUBLIC cxx_std_20)
target_link_libraries(bsdf_gen_scene PUBLIC bsdf::reduce)

add_library(bsdf_gen_io STATIC
  src/io/mesh_reader.cpp
  src/io/mgf_reader.cpp
  src/io/mgf_writer.cpp
  src/io/obj_reader.cpp
  src/io/obj_writer.cpp
  src/io/radiance_reader.cpp
  src/io/radiance_bsdf_material.cpp
  src/io/radiance_genblinds.cpp
  src/io/radiance_writer.cpp
  src/io/raypath.cpp
  src/io/scene_input.cpp
)
target_link_libraries(bsdf_gen_io PUBLIC bsdf_gen_scene PRIVATE OpenMeshCore)

add_library(bsdf_gen_trace STATIC
  src/trace/embree_scene.cpp
  src/trace/incident.cpp
  src/trace/leak_probe.cpp
  src/trace/openness.cpp
  src/trace/photon_tracer.cpp
)
target_link_libraries(bsdf_gen_trace PUBLIC bsdf_gen_io embree TBB::tbb)

add_library(bsdf_gen_generate STATIC
  src/generate/bsdf_output.cpp
  src/generate/cell_tracer.cpp
  src/generate/checkpoint.cpp
  src/generate/distributed.cpp
  src/generate/distributed_wire.cpp
  src/generate/error_estimate.cpp
  src/generate/generator.cpp
  src/generate/ranks.cpp
  src/generate/round_plan.cpp
)
target_link_libraries(bsdf_gen_generate PUBLIC bsdf_gen_trace)

add_library(bsdf_gen_package STATIC
  src/package/pkgbsdf.cpp
  src/package/pkgbsdf_geometry.cpp
)
target_link_libraries(bsdf_gen_package PUBLIC bsdf_gen_generate)

add_library(bsdf_gen_job STATIC
  src/job/genbsdf_job.cpp
  src/job/genbsdf_options.cpp
  src/job/job_farm.cpp
)
target_link_libraries(bsdf_gen_job PUBLIC bsdf_gen_package)

if(FASTBSDF_HAVE_MPI)
  add_library(bsdf_gen_mpi STATIC src/mpi/mpi_session.cpp)
  target_link_libraries(bsdf_gen_mpi PUBLIC bsdf_gen_generate PRIVATE MPI::MPI_CXX)
  add_dependencies(bsdf_gen_mpi check_gen_stages)
endif()

# The whole library, for the tools and tests.
add_library(bsdf_gen INTERFACE)
target_link_libraries(bsdf_gen INTERFACE bsdf_gen_job)
add_library(bsdf::gen ALIAS bsdf_gen)

foreach(stage_target bsdf_gen_scene bsdf_gen_io bsdf_gen_trace bsdf_gen_generate bsdf_gen_package bsdf_gen_job)
  add_dependencies(${stage_target} check_gen_stages)
endforeach()
