// BSDF proxy scenes (seed paper §3.1; spec/pkgbsdf.md): a BSDF XML file with
// embedded MGF geometry becomes a Radiance scene of rectangular proxy surfaces
// carrying a BSDF material plus the detail geometry in metres; and the reverse,
// embedding geometry into an existing XML file (pkgbsdf.md §6).
//
// Conventions (pkgbsdf.md §4-5): the BSDF frame is the world frame (X right, Y up,
// +Z toward the room = Radiance front); the device lies in -t <= z <= 0, centred
// on the Z axis; the front proxy sits at z = +t (just in front of the room-side
// face), the back proxy at z = -t, a file without geometry gets one proxy at z = 0.
// Both proxies are counter-clockwise from +Z (normal +Z) with up vector +Y.
//
// This header includes neither libreduce/xml/bsdf_document.h nor libgen/scene/scene.h: both
// define a bsdf::Material, so the document side (pkgbsdf.cpp) and the geometry side
// (pkgbsdf_geometry.cpp) live in separate translation units and meet here in plain
// types.
#pragma once

#include <libgen/io/raypath.h>

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <libreduce/basis/vec.h>

namespace bsdf {

using PkgWarning = std::function<void(const std::string&)>;

// --- names and input (pkgbsdf.md §2-3) ------------------------------------------

// SDclipName's rule on the name without directory: drop everything from the last
// '.', unless that '.' is the first or second character; keep the last 127 characters.
std::string proxy_base_name(std::string_view file);
// True if the name ends in ".xml" (any case) and is at least 5 characters long.
bool has_xml_extension(std::string_view file);
// pkgBSDF's search for its inputs: resolve_bsdf_path (io/raypath.h).

// --- what the XML file gives (document side) -------------------------------------

struct ProxySource {
    std::string path;          // the file read
    std::string name;          // proxy_base_name of the file
    std::string material_name, manufacturer;
    double width = 0, height = 0, thickness = 0;  // metres
    bool has_geometry = false;
    std::string mgf;           // MGFblock text verbatim
    std::string mgf_unit;      // its unit attribute ("meter" when absent)
    std::string mgf_metres;    // the text wrapped in "xf -s f" when not in metres (xml-format.md §4)
    // A non-diffuse back reflection ("Reflection Front") survives Lambertian
    // extraction: the condition for the back proxy (pkgbsdf.md §4 item 4).
    bool nondiffuse_back_reflection = false;
};

// Loads the file fully (the BSDF must be usable: xml_reader + Bsdf) and, for the
// proxies, checks width and height > 1e-6 m ("zero width or height"); geometry
// extraction does not need them. Throws InputError.
ProxySource read_proxy_source(const std::string& path, bool need_dimensions = true);

// --- the proxy scene ---------------------------------------------------------------

struct ProxyFace {
    std::string material;   // m_<name><sfx>
    std::string surface;    // <name><sfx>
    double offset = 0;      // z = t, -t or 0
    double thickness = 0;   // the BSDF material's thickness argument, offset * 1.00004
    double z = 0;           // the polygon's plane: offset*0.00002 (>= 0) or offset*1.00002 (< 0)
    Vec3 lo, hi;            // the rectangle's corners (lo.z == hi.z == z)
};

// The proxies of pkgbsdf.md §4 item 4, front first.
std::vector<ProxyFace> proxy_faces(const ProxySource& src);

// The header lines and the proxy primitives exactly as §4 prints them; `prog` is
// the "Produced by" program name.
std::string proxy_scene_text(const ProxySource& src, const std::vector<ProxyFace>& faces, const std::string& prog);

// --- the detail geometry (geometry side) ------------------------------------------

// Parses MGF text (in metres) and writes it as Radiance primitives (radiance_writer.h).
// `label` names the text in errors. Throws InputError for malformed MGF.
std::string mgf_to_radiance(const std::string& mgf, const std::string& label, const PkgWarning& warn = {});

struct ObjText {
    std::string obj, mtl;
};
// The geometry as Wavefront OBJ + MTL in metres; `mtl_name` is written in the
// mtllib line (empty: none).
ObjText mgf_to_obj(const std::string& mgf, const std::string& label, const std::string& mtl_name,
                   const PkgWarning& warn = {});

struct GeometrySummary {
    std::size_t faces = 0;
    double area = 0;       // m^2
    Vec3 lo, hi;           // bounding box, metres
};
GeometrySummary summarize_mgf(const std::string& mgf, const std::string& label, const PkgWarning& warn = {});

// --- packaging (pkgbsdf.md §6) ------------------------------------------------------

struct EmbeddableGeometry {
    std::string mgf;           // MGF text in the file's own unit
    GeometrySummary summary;   // in metres
};
// Reads MGF, OBJ or Radiance geometry (by extension, scene_input.h) whose lengths
// are in `meters_per_unit`. MGF without includes is kept as written; anything else
// is loaded and rewritten by mgf_writer.h (faces, materials, objects).
EmbeddableGeometry geometry_for_embedding(const std::string& file, double meters_per_unit,
                                          const PkgWarning& warn = {});

// Centres the geometry on the Z axis in x and y the way genBSDF does
// (pkgbsdf.md §6 item 1): the text is wrapped in "xf -t -(x0+x1)/2 -(y0+y1)/2 0"
// ... "xf" (file units, "%f"), and the summary moves with it.
void center_in_xy(EmbeddableGeometry& g, double meters_per_unit);

// Inserts the MGF into the XML text as wrapBSDF -g does (Geometry format="MGF",
// MGFblock unit="<unit>", text escaped), touching nothing else of the file: an
// existing MGFblock is replaced, an existing Geometry element keeps its other
// children, a missing one is added after Material. The result is parsed again
// (read back, geometry compared) before it is returned. Throws InputError /
// UsageError (unknown unit).
std::string embed_geometry(const std::string& xml_text, const std::string& source, const std::string& mgf,
                           const std::string& unit);

// Replaces or adds Material children as wrapBSDF -f does (xml-format.md §10):
// nicknames m n d c ef eb tir eo t h w or full names (case-insensitive); an
// existing element's text is replaced in place (the first one, if the file
// repeats it), a missing one is appended as the last child of Material; Thickness,
// Height and Width get unit="<unit>". Unknown names are added literally, with a
// warning in `warnings`. Nothing else of the text changes. Throws UsageError for
// a bad unit or a file without a Material element.
std::string assign_material_fields(const std::string& xml_text, const std::string& source,
                                   const std::vector<std::pair<std::string, std::string>>& fields,
                                   const std::string& unit, std::vector<std::string>& warnings);

// The whole packaging step (pkgbsdf.md §6 item 3): field assignments, then the
// geometry; the result must load as a usable BSDF (Visible data). Dimensions of the
// result in metres (0 when absent) for the box check.
struct PackageRequest {
    std::string mgf;
    std::string unit = "meter";
    std::vector<std::pair<std::string, std::string>> fields;  // -f, in order
};
struct PackageResult {
    std::string xml;
    double width = 0, height = 0, thickness = 0;
    std::vector<std::string> warnings;
};
PackageResult package_geometry(const std::string& xml_text, const std::string& source, const PackageRequest& request);

// Warnings for a geometry box that does not fit the file's dimensions
// (pkgbsdf.md §6 items 1 and 4): not centred in x, y (1 % of the largest size),
// outside -t <= z <= 0, or wider, higher or deeper than the file says by over 1 %.
std::vector<std::string> check_geometry_box(const GeometrySummary& g, double width, double height, double thickness);

}  // namespace bsdf
