// Options shared by the scene readers, and loading by file type.
//
// Readers throw InputError (file:line: message) for input they cannot use and
// report everything they handle anyway (ignored entities, degenerate or non-planar
// polygons, unsupported materials) through `warn`; the library never prints.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <libgen/scene/scene.h>
#include <libgen/scene/tessellate.h>
#include <libreduce/core/error.h>
#include <libreduce/xml/bsdf_document.h>

namespace bsdf {

using WarningSink = std::function<void(const std::string&)>;

struct ReadOptions {
    WarningSink warn;                               // null: warnings are dropped
    double area_tolerance = kDefaultAreaTolerance;  // curved primitives (tessellate.h)
    double planarity_tolerance = 1e-3;              // relative to the polygon's extent
    // OBJ only: metres per OBJ unit (OBJ has no unit; 1 = metres, 0.001 = mm).
    // The scene keeps OBJ coordinates and labels them with this unit.
    double obj_unit = 1.0;
    // genBSDF +mgf: files whose extension does not name a format are MGF, not Radiance.
    bool mgf_by_default = false;
    // Radiance: run `!command` lines (and expand `!xform` built in). Off, such a
    // line is an error naming it (the fuzz target reads untrusted bytes this way).
    bool allow_commands = true;
    // At most this many faces per scene: beyond it a reader stops with an error at
    // the line that crossed it (nested MGF `xf -a` arrays multiply their contents,
    // and a few lines can ask for billions of faces).
    std::size_t max_faces = 50000000;
    // Radiance BSDF / aBSDF materials: the band whose data of their XML files is
    // traced (a band run reads its scene with its own), and its name for messages.
    Spectrum spectrum = Spectrum::Visible;
    std::string band = "Visible";
    void warning(const std::string& msg) const {
        if (warn) warn(msg);
    }
};

// Throws InputError at `loc` when `scene` already holds options.max_faces faces;
// `hint` (if any) ends the message.
void check_face_limit(const Scene& scene, const ReadOptions& options, const FileLoc& loc, const char* hint = nullptr);

enum class SceneFormat { mgf, radiance, obj, mesh };

// By extension: .mgf -> MGF, .obj -> OBJ, .ply/.off/.stl/.om -> OpenMesh (mesh_reader.h),
// anything else (.rad, .vf, ...) -> Radiance, or MGF with mgf_by_default.
SceneFormat format_of(const std::filesystem::path& file, bool mgf_by_default = false);

// Loads and merges files (as genBSDF concatenates its inputs). Throws InputError.
Scene load_scene(const std::vector<std::filesystem::path>& files, const ReadOptions& options);
Scene load_scene(const std::filesystem::path& file, const ReadOptions& options);

}  // namespace bsdf
