// MGF 2.0 reader (spec/mgf-subset.md Part A): contexts (v, c, m), objects,
// transforms with arrays (xf -a), includes (relative to the including file), faces
// (f, fh), and the curved primitives sph, cyl, cone, ring, torus (tessellated) and
// prism. Colours are reduced to chromaticity and photopic values (colour.h),
// materials to Radiance models by mgf2rad's rules (material.h, Material::from_mgf);
// a one-sided material gets an invisible back. `ed` is ignored with a warning;
// unknown entities (including `ies`) are warned about once each and skipped, as
// the MGF specification asks.
//
// Faces are flat: vertex normals (`n`) are kept only where an entity needs them
// (ring, torus axis); mgf2rad's smoothed triangles are not reproduced. Array
// instances do not push mgf_parser's `a<i>` object names, so the faces of all
// copies share their object's name.
#pragma once

#include <filesystem>
#include <string>

#include <libgen/scene/scene.h>
#include <libgen/io/scene_input.h>

namespace bsdf {

Scene read_mgf(const std::filesystem::path& file, const ReadOptions& options = {});
// `name` labels errors; includes resolve against `base_dir`.
Scene read_mgf_string(const std::string& text, const std::string& name, const ReadOptions& options = {},
                      const std::filesystem::path& base_dir = ".");

}  // namespace bsdf
