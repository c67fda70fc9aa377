# libreduce: grids to tensor trees and XML, and XML back to a queryable BSDF (the
# BSDF library). It knows nothing about geometry or ray tracing (no Embree, no
# OpenMesh). Its stages, in order, each a library that links only the ones
# before it (ARCHITECTURE.md):
#   core   errors, keyword comparison, the output-file policy
#   basis  vectors, Shirley-Chiu, Hilbert curves, Klems bases, tensor coordinates
#   tree   full-resolution grids, the reducer, the tree text
#   xml    the BSDF document model, its reader and writer
#   bsdf   the queryable BSDF: evaluation, sampling, integrals, Klems conversion,
#          reciprocity, libBSDF compatibility
fastbsdf_stage_check(check_reduce_stages ${CMAKE_CURRENT_SOURCE_DIR} libreduce ${FASTBSDF_REDUCE_STAGES})

add_library(bsdf_reduce_core STATIC src/core/output_file.cpp)
target_include_directories(bsdf_reduce_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(bsdf_reduce_core PUBLIC cxx_std_20)

add_library(bsdf_reduce_basis STATIC
  src/basis/shirley_chiu.cpp
  src/basis/tensor_coords.cpp
  src/basis/hilbert.cpp
  src/basis/klems_basis.cpp
  src/basis/klems_patch_table.cpp
)
target_link_libraries(bsdf_reduce_basis PUBLIC bsdf_reduce_core)

add_library(bsdf_reduce_tree STATIC
  src/tree/grid.cpp
  src/tree/grid_ascii.cpp
  src/tree/tensor_tree.cpp
  src/tree/noise_reduce.cpp
  src/tree/reduce_like.cpp
  src/tree/tree_text.cpp
  src/tree/zero_fill.cpp
)
target_link_libraries(bsdf_reduce_tree PUBLIC bsdf_reduce_basis TBB::tbb)

add_library(bsdf_reduce_xml STATIC
  src/xml/bsdf_document.cpp
  src/xml/xml_reader.cpp
  src/xml/xml_writer.cpp
)
target_link_libraries(bsdf_reduce_xml PUBLIC bsdf_reduce_tree PRIVATE LibXml2::LibXml2)

add_library(bsdf_reduce_bsdf STATIC
  src/bsdf/bsdf.cpp
  src/bsdf/klems_conversion.cpp
  src/bsdf/radiance_perturbation.cpp
  src/bsdf/reciprocity.cpp
)
target_link_libraries(bsdf_reduce_bsdf PUBLIC bsdf_reduce_xml TBB::tbb)

# The whole library, for the tools and tests.
add_library(bsdf_reduce INTERFACE)
target_link_libraries(bsdf_reduce INTERFACE bsdf_reduce_bsdf)
add_library(bsdf::reduce ALIAS bsdf_reduce)

foreach(stage_target bsdf_reduce_core bsdf_reduce_basis bsdf_reduce_tree bsdf_reduce_xml bsdf_reduce_bsdf)
  add_dependencies(${stage_target} check_reduce_stages)
endforeach()
