#include <libgen/io/obj_writer.h>

#include "text_io.h"

#include <charconv>

namespace bsdf {

namespace {

std::string num(double v) { return detail::shortest(v); }

std::string ident(const std::string& s) {
    std::string o;
    for (char c : s) o += (static_cast<unsigned char>(c) < 33) ? '_' : c;
    return o.empty() ? std::string("unnamed") : o;
}

void rgb(std::ostream& o, const char* key, Chromaticity c, double y) {
    const Rgb v = rgb_from_xy(c, y);
    o << key << ' ' << num(v.r) << ' ' << num(v.g) << ' ' << num(v.b) << '\n';
}

}  // namespace

void write_obj(std::ostream& out, const Scene& scene, const std::string& mtl_file) {
    out << "# fastbsdf scene: " << scene.faces.size() << " faces; 1 unit = " << num(scene.meters_per_unit) << " m\n";
    if (!mtl_file.empty()) out << "mtllib " << mtl_file << '\n';
    for (const Vec3& v : scene.vertices) out << "v " << num(v.x) << ' ' << num(v.y) << ' ' << num(v.z) << '\n';
    std::uint32_t object = 0, material = ~0u;
    for (const Face& f : scene.faces) {
        if (f.object != object) {
            object = f.object;
            out << "g " << ident(scene.objects[object]) << '\n';
        }
        if (f.material[0] != material) {
            material = f.material[0];
            out << "usemtl " << ident(scene.materials[material].name()) << '\n';
        }
        out << 'f';
        for (std::uint32_t v : f.loop) out << ' ' << v + 1;
        out << '\n';
    }
}

void write_mtl(std::ostream& out, const Scene& scene) {
    for (std::size_t i = 1; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        const MgfMaterial& g = m.mgf();
        out << "newmtl " << ident(m.name()) << '\n';
        const double d = 1 - g.ts;
        // obj_reader scales by d, so undo it here.
        rgb(out, "Kd", g.rd_c, d > 0 ? g.rd / d : 0);
        rgb(out, "Ks", g.rs_c, d > 0 ? g.rs / d : 0);
        if (g.rs > 0 && g.rs_a > 0) out << "Ns " << num(2 / (g.rs_a * g.rs_a) - 2) << '\n';
        if (g.ts > 0) {
            rgb(out, "Tf", g.ts_c, 1);
            out << "d " << num(d) << '\n';
        }
        if (g.nr != 1) out << "Ni " << num(g.nr) << '\n';
    }
}

}  // namespace bsdf
