// Other mesh formats through OpenMesh's readers: PLY, OFF, STL (ASCII or binary)
// and OpenMesh's own OM. These carry no materials, so every face gets one
// two-sided grey Lambertian material ("mesh_default", rd 0.5) and one object named
// after the file; coordinates are labelled with options.obj_unit like OBJ.
//
// OpenMesh builds a halfedge mesh, which cannot hold non-manifold faces: OpenMesh 9
// re-adds such faces with duplicated vertices, which keeps the geometry; its
// messages become one warning with their count. OBJ (obj_reader.h) needs no such
// repair. OpenMesh's message streams are global: do not read meshes concurrently.
#pragma once

#include <filesystem>

#include <libgen/scene/scene.h>
#include <libgen/io/scene_input.h>

namespace bsdf {

// True for the extensions read_mesh handles (.ply .off .stl .om, any case).
bool is_openmesh_format(const std::filesystem::path& file);

Scene read_mesh(const std::filesystem::path& file, const ReadOptions& options = {});

}  // namespace bsdf
