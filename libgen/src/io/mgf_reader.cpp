// MGF reader; entity semantics from spec/mgf-subset.md §1-5.
#include <libgen/io/mgf_reader.h>

#include "text_io.h"

#include <libgen/scene/polygon.h>
#include <libgen/scene/xform.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace bsdf {

namespace {

struct Entity {
    std::vector<std::string> tok;
    FileLoc loc;
};

// Splits MGF text into entities: one per line, backslash-newline continues,
// LF / CR / CR LF end lines, '#' lines are comments (§1).
std::vector<Entity> split_entities(const std::string& text, const std::string& file) {
    std::vector<Entity> out;
    std::string joined;
    long line = 1, start_line = 1;
    std::size_t i = 0;
    auto finish = [&] {
        Entity e;
        std::size_t k = 0;
        while (k < joined.size()) {
            while (k < joined.size() && joined[k] == ' ') ++k;
            const std::size_t b = k;
            while (k < joined.size() && joined[k] != ' ') ++k;
            if (k > b) e.tok.emplace_back(joined, b, k - b);
        }
        if (!e.tok.empty() && e.tok[0][0] != '#') {
            e.loc = {file, start_line};
            out.push_back(std::move(e));
        }
        joined.clear();
    };
    while (i < text.size()) {
        const char c = text[i];
        if (c == '\r' || c == '\n') {
            const bool cont = !joined.empty() && joined.back() == '\\';
            if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
            ++i;
            ++line;
            if (cont) {
                joined.back() = ' ';
            } else {
                finish();
                start_line = line;
            }
            continue;
        }
        joined.push_back(c == '\t' ? ' ' : c);
        ++i;
    }
    finish();
    return out;
}

using detail::read_text;

struct VertexCtx {
    Vec3 p;
    Vec3 n;
    bool has_normal = false;
};

class MgfReader {
public:
    explicit MgfReader(const ReadOptions& o) : opt_(o) { xf_.push_back(Transform{}); }

    Scene scene;

    void run_text(const std::string& text, const std::string& name, const std::filesystem::path& dir) {
        const auto ents = split_entities(text, name);
        run(ents, 0, ents.size(), dir);
    }

private:
    const ReadOptions& opt_;
    std::map<std::string, VertexCtx> vertices_;
    VertexCtx unnamed_v_;
    std::string cur_v_;  // "" = unnamed
    std::map<std::string, Chromaticity> colours_;
    Chromaticity unnamed_c_;
    std::string cur_c_;
    std::map<std::string, MgfMaterial> materials_;
    MgfMaterial unnamed_m_;
    std::string cur_m_;
    std::map<std::string, std::pair<MgfMaterial, std::array<std::uint32_t, 2>>> realised_;
    std::vector<std::string> objects_;
    std::vector<Transform> xf_;
    std::set<std::string> warned_;
    int include_depth_ = 0;
    std::uint32_t object_ = 0;
    bool object_valid_ = false;  // object_ matches objects_
    static constexpr std::size_t kMaxObjectDepth = 100;
    static constexpr std::size_t kEntitiesPerFace = 16;  // entities read, at most, per face allowed
    std::size_t executed_ = 0;

    void warn_once(const std::string& key, const std::string& msg) {
        if (warned_.insert(key).second) opt_.warning(msg);
    }

    VertexCtx& cur_vertex() { return cur_v_.empty() ? unnamed_v_ : vertices_[cur_v_]; }
    Chromaticity& cur_colour() { return cur_c_.empty() ? unnamed_c_ : colours_[cur_c_]; }
    MgfMaterial& cur_material() { return cur_m_.empty() ? unnamed_m_ : materials_[cur_m_]; }

    const VertexCtx& vertex(const std::string& name, const FileLoc& loc) {
        const auto it = vertices_.find(name);
        if (it == vertices_.end()) throw InputError(loc, "undefined vertex '" + name + "'");
        return it->second;
    }

    static void need(const Entity& e, std::size_t lo, std::size_t hi, const char* usage) {
        const std::size_t n = e.tok.size() - 1;
        if (n < lo || n > hi) throw InputError(e.loc, "wrong number of arguments to '" + e.tok[0] + "' (" + usage + ")");
    }
    double num(const Entity& e, std::size_t i) { return parse_number(e.tok[i], e.loc); }

    // Named context handling shared by v, c, m (§2).
    template <class T>
    void context(const Entity& e, std::map<std::string, T>& named, T& unnamed, std::string& cur, const char* what) {
        const auto& t = e.tok;
        if (t.size() == 1) {
            unnamed = T{};
            cur.clear();
        } else if (t.size() == 2) {
            if (!named.count(t[1])) throw InputError(e.loc, std::string("undefined ") + what + " '" + t[1] + "'");
            cur = t[1];
        } else if (t.size() >= 3 && t[2] == "=" && t.size() <= 4) {
            T v{};
            if (t.size() == 4) {
                const auto it = named.find(t[3]);
                if (it == named.end()) throw InputError(e.loc, std::string("undefined ") + what + " '" + t[3] + "'");
                v = it->second;
            }
            named[t[1]] = v;
            cur = t[1];
        } else {
            throw InputError(e.loc, std::string("bad ") + what + " context entity");
        }
    }

    std::array<std::uint32_t, 2> material_indices() {
        const std::string name = cur_m_.empty() ? "mat" : cur_m_;
        const MgfMaterial& m = cur_material();
        auto it = realised_.find(name);
        if (it != realised_.end() && it->second.first == m) return it->second.second;
        Material mat = Material::from_mgf(name, m);
        if (mat.is_invisible()) {
            realised_[name] = {m, {kInvisibleMaterial, kInvisibleMaterial}};
            return {kInvisibleMaterial, kInvisibleMaterial};
        }
        const bool dielectric = mat.type() == MaterialType::dielectric;
        const std::uint32_t idx = scene.add_material(std::move(mat));
        const std::array<std::uint32_t, 2> sides{idx, (m.sides == 1 && !dielectric) ? kInvisibleMaterial : idx};
        realised_[name] = {m, sides};
        return sides;
    }

    std::uint32_t object() {
        if (object_valid_) return object_;
        std::string path;
        for (const auto& o : objects_) {
            if (!path.empty()) path += '.';
            path += o;
        }
        object_ = scene.object_index(path);
        object_valid_ = true;
        return object_;
    }

    // Transforms a local loop, orients it, checks it and adds it as a face.
    void emit(Loop loop, const FileLoc& loc, const char* what) {
        const Transform& t = xf_.back();
        for (Vec3& p : loop) p = t.point(p);
        if (t.mirrored) std::reverse(loop.begin(), loop.end());
        const PolygonInfo info = analyse_polygon(loop);
        if (info.degenerate()) {
            opt_.warning(loc.str() + ": degenerate " + what + " (no area) skipped");
            return;
        }
        if (info.nonplanar(opt_.planarity_tolerance)) {
            std::ostringstream s;
            s << loc.str() << ": non-planar " << what << " (deviation " << info.max_deviation << " of extent "
              << info.extent << "), triangulated";
            opt_.warning(s.str());
        }
        check_face_limit(scene, opt_, loc, "nested xf arrays multiply their contents");
        const auto mats = material_indices();
        std::vector<std::uint32_t> idx;
        idx.reserve(loop.size());
        for (Vec3 p : loop) idx.push_back(scene.add_vertex(p));
        scene.add_face(idx, mats[0], mats[1], object());
    }

    void emit_all(std::vector<Loop> loops, const FileLoc& loc, const char* what) {
        for (auto& l : loops) emit(std::move(l), loc, what);
    }

    static std::size_t matching_xf(const std::vector<Entity>& ents, std::size_t i, std::size_t end) {
        int depth = 0;
        for (std::size_t j = i; j < end; ++j) {
            if (ents[j].tok[0] != "xf") continue;
            if (ents[j].tok.size() > 1)
                ++depth;
            else if (--depth == 0)
                return j;
        }
        return end;
    }

    void with_transform(const XfSpec& spec, const std::function<void()>& body) {
        for (const XfInstance& inst : spec.instances()) {
            xf_.push_back(inst.transform.then(xf_.back()));  // nested applies first (§4)
            body();
            xf_.pop_back();
        }
    }

    void run(const std::vector<Entity>& ents, std::size_t begin, std::size_t end, const std::filesystem::path& dir) {
        for (std::size_t i = begin; i < end; ++i) {
            const Entity& e = ents[i];
            const std::string& k = e.tok[0];
            if (k == "xf") {
                if (e.tok.size() == 1) {
                    warn_once("xf-pop", e.loc.str() + ": 'xf' end without a matching 'xf' ignored");
                    continue;
                }
                const XfSpec spec = parse_xf({e.tok.begin() + 1, e.tok.end()}, e.loc);
                const std::size_t j = matching_xf(ents, i, end);
                if (j == end) opt_.warning(e.loc.str() + ": 'xf' not closed before the end of the file");
                with_transform(spec, [&] { run(ents, i + 1, j, dir); });
                i = j;
            } else {
                // Arrays repeat their entities (colours, vertices, materials as much
                // as faces): the face limit alone would not stop a nest of arrays
                // that makes no faces.
                if (++executed_ > kEntitiesPerFace * opt_.max_faces)
                    throw InputError(e.loc, "more than " + std::to_string(kEntitiesPerFace * opt_.max_faces) +
                                                " entities to read: the scene is too large (nested xf arrays "
                                                "multiply their contents)");
                entity(e, dir);
            }
        }
    }

    void include(const Entity& e, const std::filesystem::path& dir) {
        if (e.tok.size() < 2) throw InputError(e.loc, "'i' needs a file name");
        std::filesystem::path p = e.tok[1];
        if (p.is_relative()) p = dir / p;
        if (!std::filesystem::exists(p)) throw InputError(e.loc, "include file '" + p.string() + "' not found");
        if (include_depth_ > 32) throw InputError(e.loc, "includes nested too deeply (recursive include?)");
        const std::string text = read_text(p, e.loc);
        const auto ents = split_entities(text, p.string());
        auto body = [&] {
            ++include_depth_;
            run(ents, 0, ents.size(), p.parent_path());
            --include_depth_;
        };
        if (e.tok.size() > 2)
            with_transform(parse_xf({e.tok.begin() + 2, e.tok.end()}, e.loc), body);
        else
            body();
    }

    // One entity: the handlers below in turn; an unknown entity is warned about once.
    void entity(const Entity& e, const std::filesystem::path& dir) {
        const std::string& k = e.tok[0];
        if (context_entity(e) || material_entity(e) || structure_entity(e, dir) || geometry_entity(e)) return;
        warn_once("unknown:" + k, e.loc.str() + ": unknown MGF entity '" + k + "' skipped");
    }

    // Vertex and colour contexts and their attributes (MGF §3). False for any other entity.
    bool context_entity(const Entity& e) {
        const std::string& k = e.tok[0];
        const auto& t = e.tok;
        if (k == "v") {
            context(e, vertices_, unnamed_v_, cur_v_, "vertex");
        } else if (k == "p") {
            need(e, 3, 3, "p x y z");
            cur_vertex().p = {num(e, 1), num(e, 2), num(e, 3)};
        } else if (k == "n") {
            need(e, 3, 3, "n dx dy dz");
            const Vec3 n{num(e, 1), num(e, 2), num(e, 3)};
            VertexCtx& v = cur_vertex();
            v.has_normal = dot(n, n) > 0;
            v.n = v.has_normal ? normalize(n) : Vec3{};
        } else if (k == "c") {
            context(e, colours_, unnamed_c_, cur_c_, "colour");
        } else if (k == "cxy") {
            need(e, 2, 2, "cxy x y");
            const double x = num(e, 1), y = num(e, 2);
            if (x < 0 || y <= 0 || x + y > 1) throw InputError(e.loc, "chromaticity out of range");
            cur_colour() = {x, y};
        } else if (k == "cspec") {
            if (t.size() < 5) throw InputError(e.loc, "'cspec' needs lmin lmax and at least 2 values");
            std::vector<double> v;
            for (std::size_t i = 3; i < t.size(); ++i) v.push_back(num(e, i));
            try {
                cur_colour() = xy_from_spectrum(num(e, 1), num(e, 2), v);
            } catch (const std::invalid_argument& x) {
                throw InputError(e.loc, x.what());
            }
        } else if (k == "cct") {
            need(e, 1, 1, "cct T");
            const double T = num(e, 1);
            try {
                cur_colour() = xy_from_spectrum(blackbody_spectrum(T));
            } catch (const std::invalid_argument& x) {
                throw InputError(e.loc, x.what());
            }
        } else if (k == "cmix") {
            if (t.size() < 3 || (t.size() - 1) % 2) throw InputError(e.loc, "'cmix' needs weight colour pairs");
            double X = 0, Y = 0, Z = 0;
            for (std::size_t i = 1; i + 1 < t.size(); i += 2) {
                const double w = num(e, i);
                const auto it = colours_.find(t[i + 1]);
                if (it == colours_.end()) throw InputError(e.loc, "undefined colour '" + t[i + 1] + "'");
                const Chromaticity c = it->second;
                X += w * c.x / c.y;
                Y += w;
                Z += w * (1 - c.x - c.y) / c.y;
            }
            if (!(X + Y + Z > 0)) throw InputError(e.loc, "'cmix' weights sum to zero");
            cur_colour() = {X / (X + Y + Z), Y / (X + Y + Z)};
        } else {
            return false;
        }
        return true;
    }

    // The material context and its attributes. False for any other entity.
    bool material_entity(const Entity& e) {
        const std::string& k = e.tok[0];
        const auto& t = e.tok;
        if (k == "m") {
            context(e, materials_, unnamed_m_, cur_m_, "material");
        } else if (k == "sides") {
            need(e, 1, 1, "sides 1|2");
            const long s = parse_integer(t[1], e.loc, "sides");
            if (s != 1 && s != 2) throw InputError(e.loc, "sides must be 1 or 2");
            cur_material().sides = int(s);
        } else if (k == "rd" || k == "td" || k == "ed") {
            need(e, 1, 1, "value");
            const double v = num(e, 1);
            if (v < 0 || (k != "ed" && v > 1)) throw InputError(e.loc, k + " out of range: " + t[1]);
            MgfMaterial& m = cur_material();
            if (k == "rd") { m.rd = v; m.rd_c = cur_colour(); }
            if (k == "td") { m.td = v; m.td_c = cur_colour(); }
            if (k == "ed") {
                m.ed = v;
                warn_once("ed", e.loc.str() + ": 'ed' (emittance) ignored: emitters do not belong in a CFS model");
            }
        } else if (k == "rs" || k == "ts") {
            need(e, 2, 2, "value roughness");
            const double v = num(e, 1), a = num(e, 2);
            if (v < 0 || v > 1 || a < 0) throw InputError(e.loc, k + " out of range");
            MgfMaterial& m = cur_material();
            if (k == "rs") { m.rs = v; m.rs_a = a; m.rs_c = cur_colour(); }
            else { m.ts = v; m.ts_a = a; m.ts_c = cur_colour(); }
        } else if (k == "ir") {
            need(e, 2, 2, "ir n k");
            cur_material().nr = num(e, 1);
            cur_material().ni = num(e, 2);
        } else {
            return false;
        }
        return true;
    }

    // Objects and includes. False for any other entity.
    bool structure_entity(const Entity& e, const std::filesystem::path& dir) {
        const std::string& k = e.tok[0];
        const auto& t = e.tok;
        if (k == "o") {
            if (t.size() == 1) {
                if (objects_.empty())
                    warn_once("o-pop", e.loc.str() + ": 'o' end without an open object ignored");
                else
                    objects_.pop_back();
            } else {
                // Every face carries its object path (the names of all open objects),
                // so thousands of unclosed `o` lines would make every name huge.
                if (objects_.size() >= kMaxObjectDepth)
                    throw InputError(e.loc, "objects nested deeper than " + std::to_string(kMaxObjectDepth) +
                                                " levels (an 'o' end missing?)");
                objects_.push_back(t[1]);
            }
            object_valid_ = false;
        } else if (k == "i") {
            include(e, dir);
        } else {
            return false;
        }
        return true;
    }

    // Surfaces: faces and the curved primitives, tessellated. False for any other entity.
    bool geometry_entity(const Entity& e) {
        const std::string& k = e.tok[0];
        const auto& t = e.tok;
        if (k == "f") {
            if (t.size() < 4) throw InputError(e.loc, "face needs at least 3 vertices");
            Loop l;
            for (std::size_t i = 1; i < t.size(); ++i) l.push_back(vertex(t[i], e.loc).p);
            emit(std::move(l), e.loc, "face");
        } else if (k == "fh") {
            face_with_holes(e);
        } else if (k == "sph") {
            need(e, 2, 2, "sph vc r");
            const double r = num(e, 2);
            if (r == 0) { opt_.warning(e.loc.str() + ": sphere of radius 0 skipped"); return true; }
            emit_all(tessellate_sphere(vertex(t[1], e.loc).p, std::fabs(r), r < 0, opt_.area_tolerance), e.loc, "sphere");
        } else if (k == "cyl") {
            need(e, 3, 3, "cyl v1 r v2");
            const double r = num(e, 2);
            cone(e, vertex(t[1], e.loc).p, r, vertex(t[3], e.loc).p, r);
        } else if (k == "cone") {
            need(e, 4, 4, "cone v1 r1 v2 r2");
            cone(e, vertex(t[1], e.loc).p, num(e, 2), vertex(t[3], e.loc).p, num(e, 4));
        } else if (k == "ring") {
            need(e, 3, 3, "ring vc rmin rmax");
            const VertexCtx& c = vertex(t[1], e.loc);
            if (!c.has_normal) throw InputError(e.loc, "ring centre '" + t[1] + "' has no normal");
            const double r0 = num(e, 2), r1 = num(e, 3);
            if (r0 < 0 || r1 <= r0) throw InputError(e.loc, "ring needs 0 <= rmin < rmax");
            emit_all(tessellate_ring(c.p, c.n, r0, r1, opt_.area_tolerance), e.loc, "ring");
        } else if (k == "torus") {
            need(e, 3, 3, "torus vc rmin rmax");
            const VertexCtx& c = vertex(t[1], e.loc);
            if (!c.has_normal) throw InputError(e.loc, "torus centre '" + t[1] + "' has no normal");
            double r0 = num(e, 2), r1 = num(e, 3);
            const bool inward = r1 < 0 && r0 <= 0;
            r0 = std::fabs(r0);
            r1 = std::fabs(r1);
            if (r1 <= r0) throw InputError(e.loc, "torus needs |rmin| < |rmax|");
            emit_all(tessellate_torus(c.p, c.n, r0, r1, inward, opt_.area_tolerance), e.loc, "torus");
        } else if (k == "prism") {
            prism(e);
        } else {
            return false;
        }
        return true;
    }
    void cone(const Entity& e, Vec3 p0, double r0, Vec3 p1, double r1) {
        if ((r0 < 0 && r1 > 0) || (r0 > 0 && r1 < 0)) throw InputError(e.loc, "cone radii of opposite signs");
        if (r0 == 0 && r1 == 0) throw InputError(e.loc, "cone with both radii 0");
        if (p0 == p1) throw InputError(e.loc, "cone/cylinder with coincident end points");
        const bool inward = r0 < 0 || r1 < 0;
        emit_all(tessellate_cone(p0, p1, std::fabs(r0), std::fabs(r1), inward, opt_.area_tolerance), e.loc,
                 e.tok[0] == "cyl" ? "cylinder" : "cone");
    }

    // fh: the standard parser's seam expansion (§5).
    void face_with_holes(const Entity& e) {
        std::vector<std::vector<Vec3>> contours(1);
        for (std::size_t i = 1; i < e.tok.size(); ++i) {
            if (e.tok[i] == "-")
                contours.emplace_back();
            else
                contours.back().push_back(vertex(e.tok[i], e.loc).p);
        }
        for (const auto& c : contours)
            if (c.size() < 3) throw InputError(e.loc, "'fh' contour needs at least 3 vertices");
        Loop l = contours[0];
        for (std::size_t h = 1; h < contours.size(); ++h) {
            l.push_back(contours[h].back());
            l.insert(l.end(), contours[h].begin(), contours[h].end());
        }
        if (contours.size() > 1) l.push_back(contours[0].back());
        emit(std::move(l), e.loc, "face");
    }

    void prism(const Entity& e) {
        if (e.tok.size() < 5) throw InputError(e.loc, "prism needs at least 3 vertices and a length");
        const double len = num(e, e.tok.size() - 1);
        std::vector<Vec3> v;
        for (std::size_t i = 1; i + 1 < e.tok.size(); ++i) v.push_back(vertex(e.tok[i], e.loc).p);
        Vec3 nrm;
        for (std::size_t i = 0; i < v.size(); ++i) nrm += cross(v[i], v[(i + 1) % v.size()]);
        if (!(length(nrm) > 0)) throw InputError(e.loc, "prism end face has no area");
        nrm = normalize(nrm);
        const std::size_t n = v.size();
        std::vector<Vec3> w(n);
        for (std::size_t i = 0; i < n; ++i) w[i] = v[i] - nrm * len;
        for (std::size_t k = 0; k < n; ++k) {
            const std::size_t km = (k + n - 1) % n;
            emit({w[k], v[k], v[km], w[km]}, e.loc, "prism side");
        }
        emit(Loop(w.rbegin(), w.rend()), e.loc, "prism end");
        emit(v, e.loc, "prism end");
    }
};

}  // namespace

Scene read_mgf_string(const std::string& text, const std::string& name, const ReadOptions& options,
                      const std::filesystem::path& base_dir) {
    MgfReader r(options);
    r.run_text(text, name, base_dir);
    return std::move(r.scene);
}

Scene read_mgf(const std::filesystem::path& file, const ReadOptions& options) {
    const std::string text = read_text(file, FileLoc{file.string(), 0});
    return read_mgf_string(text, file.string(), options, file.parent_path());
}

}  // namespace bsdf
