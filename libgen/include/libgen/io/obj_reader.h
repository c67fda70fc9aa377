// Wavefront OBJ + MTL reader: v, f (v, v/t, v/t/n, v//n, negative indices), o and g
// (object names), usemtl, mtllib (relative to the OBJ file); other statements are
// warned about once and skipped.
//
// MTL -> material: the values become an MGF material, then a Radiance model by
// mgf2rad's rules (Material::from_mgf): rd = d*Y(Kd), rs = d*Y(Ks) with roughness
// sqrt(2/(Ns+2)) (the Beckmann slope matching a Phong exponent), ts = (1-d)*Y(Tf)
// (straight through, d = dissolve or 1 - Tr), ir = Ni; two-sided. A missing MTL file
// or an undefined material is a warning with file and line; such faces get a grey
// Lambertian reflector (rd 0.5).
//
// OpenMesh is not used for OBJ (it is for PLY/OFF/STL, mesh_reader.h): its halfedge
// meshes cannot hold non-manifold faces (common in CAD exports of blinds and frames)
// without duplicating vertices, and it keeps neither groups, material names nor line
// numbers for errors.
#pragma once

#include <filesystem>

#include <libgen/scene/scene.h>
#include <libgen/io/scene_input.h>

namespace bsdf {

// Coordinates are kept; the scene's unit label is options.obj_unit.
Scene read_obj(const std::filesystem::path& file, const ReadOptions& options = {});

}  // namespace bsdf
