# libreduce: directions, bases, grids, tensor trees, BSDF documents and XML.
# It knows nothing about geometry or ray tracing (no Embree, no OpenMesh).
add_library(bsdf_reduce)
add_library(bsdf::reduce ALIAS bsdf_reduce)

# Foundation: mappings, grids, tensor trees, the reducer (issue 2).
target_sources(bsdf_reduce PRIVATE
  src/shirley_chiu.cpp
  src/tensor_coords.cpp
  src/grid.cpp
  src/tensor_tree.cpp
  src/tree_text.cpp
)

# BSDF documents: Klems bases, XML, evaluation and sampling (issue 3).
target_sources(bsdf_reduce PRIVATE
  src/klems_basis.cpp
  src/bsdf_document.cpp
  src/xml_reader.cpp
  src/xml_writer.cpp
  src/atomic_file.cpp
  src/hilbert.cpp
  src/bsdf.cpp
  src/radiance_perturbation.cpp
  src/reciprocity.cpp
)

target_include_directories(bsdf_reduce PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(bsdf_reduce PUBLIC cxx_std_20)
target_link_libraries(bsdf_reduce PUBLIC TBB::tbb PRIVATE LibXml2::LibXml2)
