#include <libgen/io/obj_reader.h>

#include "text_io.h"

#include <libgen/scene/polygon.h>
#include <libgen/scene/xform.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string_view>

namespace bsdf {

namespace {

using detail::read_text;

// Splits one line into whitespace-separated views.
void split(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        const std::size_t b = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
        if (i > b) out.push_back(line.substr(b, i - b));
    }
}

double number(std::string_view t, const FileLoc& loc) {
    double v = 0;
    const char* b = t.data();
    const char* e = b + t.size();
    if (b != e && *b == '+') ++b;
    const auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e || !std::isfinite(v))
        throw InputError(loc, "malformed number '" + std::string(t) + "'");
    return v;
}

struct MtlValues {
    Rgb kd{0.8, 0.8, 0.8}, ks, tf{1, 1, 1};
    double ns = 0, d = 1, ni = 1;
    bool has_ns = false;
};

MgfMaterial to_mgf(const MtlValues& v, const std::string& name, const FileLoc& loc, const ReadOptions& opt) {
    MgfMaterial m;
    m.rd = v.d * luminance(v.kd);
    m.rd_c = xy_from_rgb(v.kd);
    m.rs = v.d * luminance(v.ks);
    m.rs_c = xy_from_rgb(v.ks);
    if (m.rs > 0) m.rs_a = v.has_ns ? std::sqrt(2.0 / (std::max(v.ns, 0.0) + 2.0)) : 0.0;
    m.ts = (1 - v.d) * luminance(v.tf);
    m.ts_c = xy_from_rgb(v.tf);
    m.nr = v.ni;
    const double sum = m.rd + m.rs + m.ts;
    if (sum > 1) {
        opt.warning(loc.str() + ": material '" + name + "' reflects and transmits more than 1; scaled to 1");
        m.rd /= sum;
        m.rs /= sum;
        m.ts /= sum;
    }
    return m;
}

class ObjReader {
public:
    ObjReader(const ReadOptions& o) : opt_(o) {}
    Scene scene;

    void read(const std::filesystem::path& file) {
        const std::string name = file.string();
        const std::string text = read_text(file, {name, 0});
        dir_ = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
        scene.meters_per_unit = opt_.obj_unit;
        std::vector<std::string_view> tok;
        std::vector<std::uint32_t> loop;
        std::size_t pos = 0;
        long line = 0;
        std::uint32_t object = 0;
        std::uint32_t material = default_material();
        const std::string_view all(text);
        while (pos < all.size()) {
            std::size_t eol = all.find('\n', pos);
            if (eol == std::string_view::npos) eol = all.size();
            std::string_view l = all.substr(pos, eol - pos);
            pos = eol + 1;
            ++line;
            // Backslash continuation (allowed by the OBJ specification).
            std::string joined;
            auto strip = [](std::string_view x) {
                while (!x.empty() && x.back() == '\r') x.remove_suffix(1);
                return x;
            };
            l = strip(l);
            while (!l.empty() && l.back() == '\\') {
                joined += std::string(l.substr(0, l.size() - 1)) + " ";
                if (pos >= all.size()) { l = {}; break; }
                eol = all.find('\n', pos);
                if (eol == std::string_view::npos) eol = all.size();
                l = strip(all.substr(pos, eol - pos));
                pos = eol + 1;
                ++line;
            }
            if (!joined.empty()) {
                joined += std::string(l);
                l = joined;
            }
            split(l, tok);
            if (tok.empty() || tok[0][0] == '#') continue;
            const FileLoc loc{name, line};
            const std::string_view k = tok[0];
            if (k == "v") {
                if (tok.size() < 4) throw InputError(loc, "vertex needs 3 coordinates");
                verts_.push_back(scene.add_vertex({number(tok[1], loc), number(tok[2], loc), number(tok[3], loc)}));
            } else if (k == "f") {
                if (tok.size() < 4) throw InputError(loc, "face needs at least 3 vertices");
                loop.clear();
                for (std::size_t i = 1; i < tok.size(); ++i) loop.push_back(vertex_index(tok[i], loc));
                face(loop, material, object, loc);
            } else if (k == "o" || k == "g") {
                std::string n;
                for (std::size_t i = 1; i < tok.size(); ++i) {
                    if (i > 1) n += ' ';
                    n.append(tok[i]);
                }
                object = scene.object_index(n);
            } else if (k == "usemtl") {
                if (tok.size() < 2) throw InputError(loc, "usemtl needs a material name");
                const std::string n(tok[1]);
                const auto it = mats_.find(n);
                if (it != mats_.end()) {
                    material = it->second;
                } else {
                    if (warned_.insert("mtl:" + n).second)
                        opt_.warning(loc.str() + ": undefined material '" + n + "'; using grey Lambertian rd 0.5");
                    material = default_material();
                }
            } else if (k == "mtllib") {
                for (std::size_t i = 1; i < tok.size(); ++i) mtllib(std::string(tok[i]), loc);
            } else if (k == "vt" || k == "vn" || k == "s" || k == "vp") {
                // texture coordinates, normals and smoothing groups do not affect flat geometry
            } else {
                if (warned_.insert("kw:" + std::string(k)).second)
                    opt_.warning(loc.str() + ": OBJ statement '" + std::string(k) + "' skipped");
            }
        }
    }

private:
    const ReadOptions& opt_;
    std::filesystem::path dir_;
    std::vector<std::uint32_t> verts_;
    std::map<std::string, std::uint32_t> mats_;
    std::set<std::string> warned_;
    std::uint32_t default_ = kInvisibleMaterial;

    std::uint32_t default_material() {
        if (default_ == kInvisibleMaterial) {
            MgfMaterial m;
            m.rd = 0.5;
            default_ = scene.add_material(Material::from_mgf("obj_default", m));
        }
        return default_;
    }

    std::uint32_t vertex_index(std::string_view t, const FileLoc& loc) {
        const std::string_view v = t.substr(0, t.find('/'));
        long i = 0;
        const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), i);
        if (ec != std::errc() || p != v.data() + v.size() || i == 0)
            throw InputError(loc, "malformed vertex index '" + std::string(t) + "'");
        const long n = long(verts_.size());
        const long k = i > 0 ? i - 1 : n + i;
        if (k < 0 || k >= n) throw InputError(loc, "vertex index " + std::to_string(i) + " out of range (" +
                                                       std::to_string(n) + " vertices so far)");
        return verts_[std::size_t(k)];
    }

    void face(const std::vector<std::uint32_t>& loop, std::uint32_t mat, std::uint32_t obj, const FileLoc& loc) {
        if (loop.size() > 3) {
            std::vector<Vec3> pts;
            pts.reserve(loop.size());
            for (auto v : loop) pts.push_back(scene.vertices[v]);
            const PolygonInfo info = analyse_polygon(pts);
            if (info.nonplanar(opt_.planarity_tolerance) && !info.degenerate()) {
                std::ostringstream s;
                s << loc.str() << ": non-planar face (deviation " << info.max_deviation << " of extent " << info.extent
                  << "), triangulated";
                opt_.warning(s.str());
            }
        }
        check_face_limit(scene, opt_, loc);
        if (!scene.add_face(loop, mat, mat, obj)) opt_.warning(loc.str() + ": degenerate face (no area) skipped");
    }

    void mtllib(const std::string& file, const FileLoc& loc) {
        std::filesystem::path p = file;
        if (p.is_relative()) p = dir_ / p;
        std::ifstream f(p, std::ios::binary);
        if (!f) {
            opt_.warning(loc.str() + ": material library '" + p.string() +
                         "' not found; its materials will be grey Lambertian rd 0.5");
            return;
        }
        std::string line;
        long n = 0;
        std::string cur;
        MtlValues v;
        FileLoc cur_loc;
        auto finish = [&] {
            if (cur.empty()) return;
            mats_[cur] = scene.add_material(Material::from_mgf(cur, to_mgf(v, cur, cur_loc, opt_)));
        };
        std::vector<std::string_view> tok;
        while (std::getline(f, line)) {
            ++n;
            split(line, tok);
            if (tok.empty() || tok[0][0] == '#') continue;
            const FileLoc l{p.string(), n};
            const std::string_view k = tok[0];
            auto rgb = [&](Rgb& c) {
                if (tok.size() >= 2 && (tok[1] == "spectral" || tok[1] == "xyz")) {
                    opt_.warning(l.str() + ": " + std::string(k) + " " + std::string(tok[1]) + " not supported; ignored");
                    return;
                }
                if (tok.size() < 2) throw InputError(l, std::string(k) + " needs a value");
                const double r = number(tok[1], l);
                c = tok.size() >= 4 ? Rgb{r, number(tok[2], l), number(tok[3], l)} : Rgb::grey(r);
            };
            auto scalar = [&] {
                if (tok.size() < 2) throw InputError(l, std::string(k) + " needs a value");
                return number(tok[1], l);
            };
            if (k == "newmtl") {
                finish();
                if (tok.size() < 2) throw InputError(l, "newmtl needs a name");
                cur = std::string(tok[1]);
                cur_loc = l;
                v = MtlValues{};
            } else if (k == "Kd") {
                rgb(v.kd);
            } else if (k == "Ks") {
                rgb(v.ks);
            } else if (k == "Tf") {
                rgb(v.tf);
            } else if (k == "Ns") {
                v.ns = scalar();
                v.has_ns = true;
            } else if (k == "d") {
                v.d = std::clamp(scalar(), 0.0, 1.0);
            } else if (k == "Tr") {
                v.d = std::clamp(1 - scalar(), 0.0, 1.0);
            } else if (k == "Ni") {
                v.ni = scalar();
            } else if (k == "Ka" || k == "Ke" || k == "illum" || k == "sharpness") {
                // ambient, emission, illumination model: no effect on scattering here
            } else if (warned_.insert("mtlkw:" + std::string(k)).second) {
                opt_.warning(l.str() + ": MTL statement '" + std::string(k) + "' ignored");
            }
        }
        finish();
    }
};

}  // namespace

Scene read_obj(const std::filesystem::path& file, const ReadOptions& options) {
    ObjReader r(options);
    r.read(file);
    return std::move(r.scene);
}

}  // namespace bsdf
