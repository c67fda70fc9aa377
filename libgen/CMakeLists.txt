# libgen: geometry to grids. Scene readers, materials, Embree tracing, tallies.
add_library(bsdf_gen)
add_library(bsdf::gen ALIAS bsdf_gen)

# Scene input (issue 4).
target_sources(bsdf_gen PRIVATE
  src/colour.cpp
  src/blinds.cpp
  src/geometry_checks.cpp
  src/material.cpp
  src/mesh_reader.cpp
  src/mgf_reader.cpp
  src/mgf_writer.cpp
  src/obj_reader.cpp
  src/obj_writer.cpp
  src/polygon.cpp
  src/radiance_reader.cpp
  src/scene.cpp
  src/scene_input.cpp
  src/tessellate.cpp
  src/xform.cpp
)

# Photon sampler (issue 5).
target_sources(bsdf_gen PRIVATE
  src/embree_scene.cpp
  src/incident.cpp
  src/photon_tracer.cpp
  src/generator.cpp
  src/bsdf_output.cpp
)

# pkgbsdf (issue 6).
target_sources(bsdf_gen PRIVATE
  src/radiance_writer.cpp
  src/pkgbsdf.cpp
  src/pkgbsdf_geometry.cpp
)

target_include_directories(bsdf_gen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(bsdf_gen PUBLIC cxx_std_20)
target_link_libraries(bsdf_gen PUBLIC bsdf::reduce TBB::tbb embree OpenMeshCore)
