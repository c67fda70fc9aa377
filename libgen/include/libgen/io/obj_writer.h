// Writes a scene as Wavefront OBJ (+ MTL): shared vertices, one `f` per face, `g`
// per object, `usemtl` per material. MTL values come from each material's MGF form:
// Kd = rd (colour), Ks = rs with Ns = 2/a^2 - 2 (inverse of obj_reader's roughness),
// d = 1 - ts, Tf = ts colour, Ni = nr. Coordinates in scene units.
#pragma once

#include <ostream>
#include <string>

#include <libgen/scene/scene.h>

namespace bsdf {

// `mtl_file` is the name written in the mtllib line (empty: no MTL reference).
void write_obj(std::ostream& obj, const Scene& scene, const std::string& mtl_file = {});
void write_mtl(std::ostream& mtl, const Scene& scene);

}  // namespace bsdf
