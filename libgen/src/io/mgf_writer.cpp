#include <libgen/io/mgf_writer.h>

#include "text_io.h"

#include <charconv>
#include <map>
#include <sstream>

namespace bsdf {

namespace {

std::string num(double v) { return detail::shortest(v); }

std::string ident(const std::string& s) {
    std::string o;
    for (char c : s) o += (c == ' ' || c == '\t' || static_cast<unsigned char>(c) < 33) ? '_' : c;
    return o;
}

void colour(std::ostream& out, Chromaticity c) {
    out << "\tc\n";
    if (!(c == Chromaticity{})) out << "\t\tcxy " << num(c.x) << ' ' << num(c.y) << '\n';
}

void material(std::ostream& out, const std::string& name, const MgfMaterial& m) {
    out << "m " << name << " =\n";
    out << "\tsides " << m.sides << '\n';
    if (m.rd > 0) { colour(out, m.rd_c); out << "\trd " << num(m.rd) << '\n'; }
    if (m.td > 0) { colour(out, m.td_c); out << "\ttd " << num(m.td) << '\n'; }
    if (m.rs > 0) { colour(out, m.rs_c); out << "\trs " << num(m.rs) << ' ' << num(m.rs_a) << '\n'; }
    if (m.ts > 0) { colour(out, m.ts_c); out << "\tts " << num(m.ts) << ' ' << num(m.ts_a) << '\n'; }
    if (m.nr != 1 || m.ni != 0) out << "\tir " << num(m.nr) << ' ' << num(m.ni) << '\n';
    if (m.ed > 0) out << "\ted " << num(m.ed) << '\n';
}

}  // namespace

void write_mgf(std::ostream& out, const Scene& scene, const MgfWriteOptions& options) {
    const double unit = options.meters_per_unit > 0 ? options.meters_per_unit : scene.meters_per_unit;
    const double f = scene.meters_per_unit / unit;
    if (!options.comment.empty()) {
        std::istringstream c(options.comment);
        for (std::string line; std::getline(c, line);) out << "# " << line << '\n';
    }
    out << "# fastbsdf scene: " << scene.faces.size() << " faces; 1 unit = " << num(unit) << " m\n";
    std::map<std::string, std::uint32_t> defined;  // material name -> index last written under it
    std::uint32_t current = ~0u;
    std::uint32_t object = 0;
    std::vector<bool> written(scene.vertices.size(), false);
    std::vector<std::string> names(scene.objects.size());  // ident() of each object, once
    for (const Face& face : scene.faces) {
        if (face.object != object) {
            if (object != 0) out << "o\n";
            object = face.object;
            if (object != 0) {
                if (names[object].empty()) names[object] = ident(scene.objects[object]);
                out << "o " << names[object] << '\n';
            }
        }
        const std::uint32_t mi = face.material[0];
        if (mi != current) {
            const Material& m = scene.materials[mi];
            const std::string name = ident(m.is_invisible() ? "void" : m.name());
            const auto it = defined.find(name);
            if (it != defined.end() && it->second == mi) {
                out << "m " << name << '\n';
            } else {
                MgfMaterial g = m.is_invisible() ? Material::invisible().mgf() : m.mgf();
                if (face.material[1] == kInvisibleMaterial && !m.is_invisible()) g.sides = 1;
                material(out, name, g);
                defined[name] = mi;
            }
            current = mi;
        }
        for (std::uint32_t v : face.loop) {
            if (written[v]) continue;
            written[v] = true;
            const Vec3 p = scene.vertices[v] * f;
            out << "v v" << v << " =\n\tp " << num(p.x) << ' ' << num(p.y) << ' ' << num(p.z) << '\n';
        }
        out << 'f';
        for (std::uint32_t v : face.loop) out << " v" << v;
        out << '\n';
    }
    if (object != 0) out << "o\n";
}

std::string mgf_string(const Scene& scene, const MgfWriteOptions& options) {
    std::ostringstream s;
    write_mgf(s, scene, options);
    return s.str();
}

}  // namespace bsdf
