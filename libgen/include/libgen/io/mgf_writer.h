// Writes a scene as MGF (spec/mgf-subset.md Part A) for embedding in the BSDF XML
// or for another tool. Every face is written as an `f` entity with its own polygon
// (meshes stay meshes; Radiance's rad2mgf drops them), materials as `m` contexts
// from their MGF description (Material::mgf), objects as `o` contexts.
//
// Coordinates are written in the output unit (`meters_per_unit`, default: the
// scene's own unit, i.e. unchanged) with the shortest decimal that reads back to the
// same double, so write -> read gives the same scene. Faces whose front material is
// invisible are written with a material named "void" that reads back as invisible.
#pragma once

#include <ostream>
#include <string>

#include <libgen/scene/scene.h>

namespace bsdf {

struct MgfWriteOptions {
    double meters_per_unit = 0;  // 0: the scene's unit
    std::string comment;         // optional first comment line(s)
};

void write_mgf(std::ostream& out, const Scene& scene, const MgfWriteOptions& options = {});
std::string mgf_string(const Scene& scene, const MgfWriteOptions& options = {});

}  // namespace bsdf
