// pkgbsdf, geometry side: embedded MGF -> Scene -> Radiance / OBJ, and geometry
// files -> MGF for embedding (spec/pkgbsdf.md §4.2, §6; mgf-subset.md §9). The
// document side is pkgbsdf.cpp; pkgbsdf.h joins the two with plain types.
#include <libgen/package/pkgbsdf.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/obj_writer.h>
#include <libgen/io/radiance_writer.h>
#include <libgen/io/scene_input.h>

namespace bsdf {

namespace {

ReadOptions options_with(const PkgWarning& warn) {
    ReadOptions o;
    o.warn = warn;
    return o;
}

GeometrySummary summary_of(const Scene& scene, double meters_per_coordinate) {
    GeometrySummary s;
    s.faces = scene.face_count();
    s.area = scene.total_area() * meters_per_coordinate * meters_per_coordinate;
    const Bounds b = scene.bounds();
    if (!b.empty()) {
        s.lo = b.lo * meters_per_coordinate;
        s.hi = b.hi * meters_per_coordinate;
    }
    return s;
}

// Whether MGF text uses the include entity `i` (the text could not stand alone
// inside an XML file).
bool has_includes(const std::string& text) {
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
        std::istringstream words(line);
        std::string first;
        if (words >> first && first == "i") return true;
    }
    return false;
}

}  // namespace

std::string mgf_to_radiance(const std::string& mgf, const std::string& label, const PkgWarning& warn) {
    const Scene scene = read_mgf_string(mgf, label, options_with(warn));
    RadianceWriteOptions o;
    o.label = "pkgbsdf " + label;
    return radiance_string(scene, o);
}

ObjText mgf_to_obj(const std::string& mgf, const std::string& label, const std::string& mtl_name,
                   const PkgWarning& warn) {
    const Scene scene = read_mgf_string(mgf, label, options_with(warn));
    std::ostringstream obj, mtl;
    obj << "# " << label << ": " << scene.face_count() << " faces, coordinates in metres\n";
    write_obj(obj, scene, mtl_name);
    write_mtl(mtl, scene);
    return {obj.str(), mtl.str()};
}

GeometrySummary summarize_mgf(const std::string& mgf, const std::string& label, const PkgWarning& warn) {
    const Scene scene = read_mgf_string(mgf, label, options_with(warn));
    return summary_of(scene, scene.meters_per_unit);
}

EmbeddableGeometry geometry_for_embedding(const std::string& file, double meters_per_unit, const PkgWarning& warn) {
    ReadOptions opt = options_with(warn);
    opt.obj_unit = meters_per_unit;
    EmbeddableGeometry g;
    if (format_of(file) == SceneFormat::mgf) {
        std::ifstream in(file, std::ios::binary);
        if (!in) throw InputError(FileLoc{file, 0}, "cannot open file");
        std::ostringstream text;
        text << in.rdbuf();
        const Scene scene = read_mgf(file, opt);  // validates; includes resolve against the file
        g.summary = summary_of(scene, meters_per_unit);
        if (!has_includes(text.str())) {
            g.mgf = text.str();
        } else {
            MgfWriteOptions w;
            w.comment = "expanded from " + file;
            g.mgf = mgf_string(scene, w);
        }
    } else {
        Scene scene = load_scene(std::filesystem::path(file), opt);
        g.summary = summary_of(scene, meters_per_unit);
        // Coordinates stay as the file gave them; the MGFblock unit says what they are.
        scene.meters_per_unit = meters_per_unit;
        MgfWriteOptions w;
        w.meters_per_unit = meters_per_unit;
        w.comment = "converted from " + file;
        g.mgf = mgf_string(scene, w);
    }
    if (g.summary.faces == 0) throw InputError(FileLoc{file, 0}, "the geometry has no faces");
    return g;
}

void center_in_xy(EmbeddableGeometry& g, double meters_per_unit) {
    const double cx = 0.5 * (g.summary.lo.x + g.summary.hi.x), cy = 0.5 * (g.summary.lo.y + g.summary.hi.y);
    char buf[128];
    std::snprintf(buf, sizeof buf, "xf -t %f %f 0\n", -cx / meters_per_unit, -cy / meters_per_unit);
    std::string text = buf + g.mgf;
    if (!text.empty() && text.back() != '\n') text += '\n';
    g.mgf = text + "xf\n";
    // The summary follows the printed (rounded) shift, as a reader of the text will.
    double dx = 0, dy = 0;
    std::sscanf(buf, "xf -t %lf %lf", &dx, &dy);
    const Vec3 d{dx * meters_per_unit, dy * meters_per_unit, 0};
    g.summary.lo += d;
    g.summary.hi += d;
}

}  // namespace bsdf
