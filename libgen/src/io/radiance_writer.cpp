#include <libgen/io/radiance_writer.h>

#include <filesystem>

#include <cstdio>
#include <map>
#include <sstream>
#include <vector>

namespace bsdf {

namespace {

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

std::string ident(const std::string& s) {
    std::string o;
    for (char c : s) o += (static_cast<unsigned char>(c) <= ' ') ? '_' : c;
    return o.empty() ? "mat" : o;
}

// mgf2rad's object(): the last <= 4 names of the object stack, each followed by '.'.
std::string object_path(const std::string& object) {
    if (object.empty()) return {};
    std::vector<std::string> names;
    std::string cur;
    for (char c : object) {
        if (c == '.') {
            names.push_back(cur);
            cur.clear();
        } else {
            cur += c;
        }
    }
    names.push_back(cur);
    std::string path;
    for (std::size_t i = names.size() > 4 ? names.size() - 4 : 0; i < names.size(); ++i)
        path += ident(names[i]) + ".";
    return path;
}

void write_material(std::ostream& out, const Material& m, bool one_sided) {
    const std::string name = ident(m.name());
    const Rgb c = m.colour();
    const std::string rgb = fmt("%f", c.r) + " " + fmt("%f", c.g) + " " + fmt("%f", c.b);
    if (m.mgf().ed > 0.1) {
        // mgf2rad item 1: a light of radiance ed/(pi*179) (WHTEFFICACY). The scene
        // keeps no colour for ed, so the light is neutral.
        const double v = m.mgf().ed / (kPi * 179);
        out << "\nvoid light " << name << "\n0\n0\n3 " << fmt("%f", v) << ' ' << fmt("%f", v) << ' ' << fmt("%f", v)
            << '\n';
        return;
    }
    switch (m.type()) {
    case MaterialType::invisible: return;  // faces use the modifier "void"
    case MaterialType::plastic:
    case MaterialType::metal:
        out << "\nvoid " << (m.type() == MaterialType::plastic ? "plastic " : "metal ") << name << "\n0\n0\n5 " << rgb
            << ' ' << fmt("%f", m.param(0)) << ' ' << fmt("%f", m.param(1)) << '\n';
        break;
    case MaterialType::trans:
        out << "\nvoid trans " << name << "\n0\n0\n7 " << rgb << "\n\t" << fmt("%f", m.param(0)) << ' '
            << fmt("%f", m.param(1)) << ' ' << fmt("%f", m.param(2)) << ' ' << fmt("%f", m.param(3)) << '\n';
        break;
    case MaterialType::glass:
        out << "\nvoid glass " << name << "\n0\n0\n4 " << rgb << ' ' << fmt("%f", m.param(0)) << '\n';
        break;
    case MaterialType::dielectric:
        // mgf2rad prints the (very small) dielectric transmission with %g.
        out << "\nvoid dielectric " << name << "\n0\n0\n5 " << fmt("%g", c.r) << ' ' << fmt("%g", c.g) << ' '
            << fmt("%g", c.b) << ' ' << fmt("%f", m.param(0)) << " 0\n";
        return;  // one-sided by nature: no mixfunc (mgf-subset.md §9 item 6 covers cases 3-5)
    case MaterialType::mirror:
        out << "\nvoid mirror " << name << "\n0\n0\n3 " << rgb << '\n';
        break;
    case MaterialType::bsdf: {
        // The material as it was read: thickness, file, up vector (evaluated,
        // in world coordinates), no function file; the extra diffuse parts.
        const BsdfLayerParams& p = m.layer()->params();
        out << "\nvoid " << (p.aperture ? "aBSDF " : "BSDF ") << name << '\n' << (p.aperture ? 5 : 6);
        if (!p.aperture) out << ' ' << fmt("%g", p.thickness);
        // The file where it was found (absolute), so the scene reads from anywhere.
        std::error_code ec;
        const std::filesystem::path where = p.path.empty() ? std::filesystem::path(p.file) : std::filesystem::absolute(p.path, ec);
        out << ' ' << where.string() << ' ' << fmt("%g", p.up.x) << ' ' << fmt("%g", p.up.y) << ' ' << fmt("%g", p.up.z)
            << " .\n0\n9";
        for (Rgb e : {p.front_r, p.back_r, p.trans}) out << ' ' << fmt("%g", e.r) << ' ' << fmt("%g", e.g) << ' ' << fmt("%g", e.b);
        out << '\n';
        return;  // front and back are the file's own
    }
    }
    if (one_sided) out << "\nvoid mixfunc " << name << "\n4 " << name << " void if(Rdot,1,0) .\n0\n0\n";
}

}  // namespace

void write_radiance(std::ostream& out, const Scene& scene, const RadianceWriteOptions& options) {
    out << "## Translated from MGF Version 2.0\n## " << options.label << '\n';
    const double f = scene.meters_per_unit;
    std::map<std::string, std::uint32_t> defined;  // Radiance name -> material index last written under it
    std::size_t nfaces = 0;
    for (const Face& face : scene.faces) {
        const std::uint32_t mi = face.material[0];
        const Material& m = scene.materials[mi];
        std::string modifier = "void";
        if (!m.is_invisible()) {
            modifier = ident(m.name());
            const auto it = defined.find(modifier);
            if (it == defined.end() || it->second != mi) {
                const bool one_sided = face.material[1] == kInvisibleMaterial;
                write_material(out, m, one_sided);
                defined[modifier] = mi;
            }
        }
        out << '\n' << modifier << " polygon " << object_path(scene.objects[face.object]) << 'f' << ++nfaces << '\n';
        out << "0\n0\n" << 3 * face.loop.size() << '\n';
        char buf[96];
        for (std::uint32_t v : face.loop) {
            const Vec3 p = scene.vertices[v] * f;
            std::snprintf(buf, sizeof buf, "%18.12g %18.12g %18.12g\n", p.x, p.y, p.z);
            out << buf;
        }
    }
}

std::string radiance_string(const Scene& scene, const RadianceWriteOptions& options) {
    std::ostringstream s;
    write_radiance(s, scene, options);
    return s.str();
}

}  // namespace bsdf
