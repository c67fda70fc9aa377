// Writes a scene as Radiance primitives in metres, the way mgf2rad translates MGF
// (spec/mgf-subset.md §9); pkgbsdf uses it for the detail geometry of its proxy
// scenes (spec/pkgbsdf.md §4.2).
//
// Conventions:
//  * Output starts with "## Translated from MGF Version 2.0" and a "## <label>"
//    line, as mgf2rad's does.
//  * A material is written (as "\nvoid <type> <name>\n0\n0\n<n> <values>", values
//    "%f") before the first face that uses it, and again whenever a face uses a
//    different material of the same name (MGF redefinition), so every face sees
//    the definition in force when it was read. Types and arguments are the
//    scene's Radiance models (Material::from_mgf applied mgf2rad's classification);
//    a one-sided MGF material gets mgf2rad's "mixfunc <m>" wrapper that makes its
//    back invisible (§9 item 6); invisible materials are the modifier "void".
//  * Faces become "<mat> polygon <path>f<k>", path = the last <= 4 names of the
//    face's object (dot-separated in Scene::objects), each followed by '.'; k counts
//    from 1; vertices in the face's counter-clockwise-from-front order, printed
//    "%18.12g" three to a line, scaled from scene units to metres.
//
// Deviations from mgf2rad, stated: curved MGF primitives arrive tessellated
// (Scene keeps planar faces only), so sph/cyl/cone/ring come out as polygons whose
// area is the tessellation's; faces with vertex normals come out flat (no T-nor
// smoothing texture); an emitter (`ed` > 0.1) becomes a neutral `light`, since the
// scene keeps no colour for `ed`; MGF comments are not carried over.
#pragma once

#include <ostream>
#include <string>

#include <libgen/scene/scene.h>

namespace bsdf {

struct RadianceWriteOptions {
    std::string label = "fastbsdf";  // the "## <label>" header line
};

void write_radiance(std::ostream& out, const Scene& scene, const RadianceWriteOptions& options = {});
std::string radiance_string(const Scene& scene, const RadianceWriteOptions& options = {});

}  // namespace bsdf
