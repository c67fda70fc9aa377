// Radiance's BSDF and aBSDF materials for the Radiance reader (doc/ray.html):
//   mod BSDF id   6+ thick BSDFfile ux uy uz funcfile [transform..]  0  0|3|6|9 reals
//   mod aBSDF id  5+ BSDFfile ux uy uz funcfile [transform..]         0  0|3|6|9 reals
// The reals are extra diffuse front reflection, back reflection and
// transmission (RGB), added to the file's.
//
// The file and the function file are found relative to the scene file's folder,
// then on RAYPATH (its ':'-separated folders, as Radiance's getpath searches
// them). Each XML file is loaded once per scene (band), and its Bsdf shared by
// every material naming it.
//
// The thickness and the up vector are expressions (Radiance's .cal syntax). We
// evaluate them where they are constants: numbers, + - * / ^, parentheses, PI,
// and names that the function file defines as constants (`name = expr;` or
// `name : expr;`, { comments }). A name that is not so defined (a variable like
// Dx, or a function) is refused with a message naming it. The transform
// arguments after the function file (as Radiance's xform appends them) rotate
// the up vector and scale the thickness, as does a built-in xform around the
// material.
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <libgen/scene/bsdf_layer.h>
#include <libgen/scene/material.h>
#include <libgen/scene/scene.h>
#include <libgen/scene/xform.h>
#include <libreduce/core/error.h>
#include <libreduce/xml/bsdf_document.h>

namespace bsdf::radiance_internal {

// The loaded XML files of one scene, by resolved path.
class BsdfFiles {
public:
    BsdfFiles(Spectrum spectrum, std::string band) : spectrum_(spectrum), band_(std::move(band)) {}
    // The Bsdf of `path` for the reader's band; throws InputError at `loc`
    // (missing band: naming the bands the file has).
    std::shared_ptr<const Bsdf> load(const std::filesystem::path& path, const FileLoc& loc);

private:
    Spectrum spectrum_;
    std::string band_;
    std::map<std::string, std::shared_ptr<const Bsdf>> files_;
};

// Finds `name` relative to `dir`, then as resolve_bsdf_path does (as given, or
// on RAYPATH: raypath.h); empty if nowhere.
std::filesystem::path find_auxiliary(const std::string& name, const std::filesystem::path& dir);

// The layer of a BSDF (aperture = false) or aBSDF material from its arguments;
// `xf` is the transform of a built-in xform around it. Throws InputError at loc.
std::shared_ptr<const BsdfLayer> read_bsdf_material(bool aperture, const std::string& id,
                                                    const std::vector<std::string>& s, const std::vector<double>& r,
                                                    const FileLoc& loc, const std::filesystem::path& dir,
                                                    const Transform& xf, BsdfFiles& files);

// The Material of a BSDF / aBSDF layer. MGF has no BSDF entity: the embedded
// geometry gets the file's hemispherical values as a grey Lambertian material.
Material bsdf_material(const std::string& id, std::shared_ptr<const BsdfLayer> layer);

// Throws InputError at loc when a BSDF material of `mat` (front, back) has its up
// vector parallel to the normal of a triangle of `scene` from `first` on (the
// face just added: every triangle of a triangulated polygon is checked).
void check_bsdf_frames(const Scene& scene, std::array<std::uint32_t, 2> mat, std::size_t first, const FileLoc& loc,
                       const std::string& type, const std::string& id);

// Evaluates a constant .cal expression with the given definitions (name ->
// expression text); throws InputError at loc naming what is not constant.
double eval_constant(const std::string& expr, const std::map<std::string, std::string>& defs, const FileLoc& loc,
                     const std::string& what);

// The constant definitions of a .cal file (name -> expression text); function
// definitions are kept under "name(" so a reference to them can be named.
std::map<std::string, std::string> read_cal_definitions(const std::string& text, const FileLoc& loc);

}  // namespace bsdf::radiance_internal
