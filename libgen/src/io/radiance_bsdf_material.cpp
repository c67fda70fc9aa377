// Radiance BSDF / aBSDF materials (radiance_bsdf_material.h).
#include "radiance_bsdf_material.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include <libgen/io/raypath.h>
#include <libreduce/xml/xml_reader.h>

#include "text_io.h"

namespace bsdf::radiance_internal {

namespace {

// Recursive descent over Radiance's expression syntax (calc's precedence:
// + -, then * /, then ^ right-associative, unary signs, primaries).
class ConstantExpr {
public:
    // `top`: the argument as written (messages name it, also from inside a
    // definition it refers to).
    ConstantExpr(const std::string& text, const std::map<std::string, std::string>& defs, const FileLoc& loc,
                 const std::string& what, std::set<std::string>& active, const std::string& top)
        : s_(text), defs_(defs), loc_(loc), what_(what), active_(active), top_(top) {}

    double value() {
        const double v = sum();
        skip();
        if (i_ != s_.size()) fail("unexpected '" + s_.substr(i_, 1) + "'");
        return v;
    }

private:
    [[noreturn]] void fail(const std::string& why) const {
        throw InputError(loc_, what_ + " '" + top_ + "': " + why);
    }
    void skip() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    bool eat(char c) {
        skip();
        if (i_ < s_.size() && s_[i_] == c) {
            ++i_;
            return true;
        }
        return false;
    }
    double sum() {
        double v = product();
        for (;;) {
            if (eat('+')) v += product();
            else if (eat('-')) v -= product();
            else return v;
        }
    }
    double product() {
        double v = power();
        for (;;) {
            if (eat('*')) v *= power();
            else if (eat('/')) v /= power();
            else return v;
        }
    }
    double power() {
        const double b = unary();
        if (eat('^')) return std::pow(b, power());
        return b;
    }
    double unary() {
        if (eat('-')) return -unary();
        if (eat('+')) return unary();
        return primary();
    }
    double primary() {
        skip();
        if (eat('(')) {
            const double v = sum();
            if (!eat(')')) fail("missing ')'");
            return v;
        }
        if (i_ >= s_.size()) fail("expression ends early");
        const char c = s_[i_];
        if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
            const char* b = s_.c_str() + i_;
            char* e = nullptr;
            const double v = std::strtod(b, &e);
            if (e == b) fail("bad number");
            i_ += std::size_t(e - b);
            return v;
        }
        if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
            std::size_t j = i_;
            while (j < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[j])) || s_[j] == '_' || s_[j] == '.'))
                ++j;
            const std::string name = s_.substr(i_, j - i_);
            i_ = j;
            skip();
            if (i_ < s_.size() && s_[i_] == '(')
                fail("calls the function " + name + "(); only constant expressions are supported");
            if (name == "PI") return kPi;
            const auto it = defs_.find(name);
            if (it == defs_.end()) {
                if (defs_.count(name + "("))
                    fail(name + " is a function; only constant expressions are supported");
                fail(name + " is not a constant (variables such as Dx, Nx or Px are not supported; define it "
                            "as a number in the function file)");
            }
            if (!active_.insert(name).second) fail(name + " is defined in terms of itself");
            const double v = ConstantExpr(it->second, defs_, loc_, what_, active_, top_).value();
            active_.erase(name);
            return v;
        }
        fail("unexpected '" + std::string(1, c) + "'");
    }

    const std::string& s_;
    const std::map<std::string, std::string>& defs_;
    const FileLoc& loc_;
    const std::string& what_;
    std::set<std::string>& active_;
    const std::string& top_;
    std::size_t i_ = 0;
};

Rgb rgb_at(const std::vector<double>& r, std::size_t k) {
    return r.size() >= k + 3 ? Rgb{r[k], r[k + 1], r[k + 2]} : Rgb{};
}

}  // namespace

double eval_constant(const std::string& expr, const std::map<std::string, std::string>& defs, const FileLoc& loc,
                     const std::string& what) {
    std::set<std::string> active;
    const double v = ConstantExpr(expr, defs, loc, what, active, expr).value();
    if (!std::isfinite(v)) throw InputError(loc, what + " '" + expr + "' is not a finite number");
    return v;
}

std::map<std::string, std::string> read_cal_definitions(const std::string& text, const FileLoc& loc) {
    // Drop { comments } (they nest in calc), then split statements at ';'.
    // (Newlines inside comments are kept, so that line numbers stay right.)
    std::string t;
    int depth = 0;
    for (char c : text) {
        if (c == '{') ++depth;
        else if (c == '}') depth = std::max(0, depth - 1);
        else if (depth == 0 || c == '\n') t += c;
    }
    std::map<std::string, std::string> defs;
    std::size_t b = 0;
    long line = 1;
    while (b < t.size()) {
        std::size_t e = t.find(';', b);
        if (e == std::string::npos) e = t.size();
        const std::string stmt = t.substr(b, e - b);
        const std::size_t lead = stmt.find_first_not_of(" \t\r\n");
        const long stmt_line = line + long(std::count(stmt.begin(), stmt.begin() + long(lead == std::string::npos ? 0 : lead), '\n'));
        line += long(std::count(stmt.begin(), stmt.end(), '\n'));
        b = e + 1;
        const std::size_t eq = stmt.find_first_of("=:");
        if (eq == std::string::npos) {
            if (lead != std::string::npos)
                throw InputError(FileLoc{loc.file, stmt_line}, "not a definition: '" + stmt.substr(lead) + "'");
            continue;
        }
        std::string name = stmt.substr(0, eq);
        name.erase(0, name.find_first_not_of(" \t\r\n"));
        name.erase(name.find_last_not_of(" \t\r\n") + 1);
        const std::size_t paren = name.find('(');
        if (paren != std::string::npos) name = name.substr(0, paren) + "(";  // a function
        defs[name] = stmt.substr(eq + 1);
    }
    return defs;
}

std::filesystem::path find_auxiliary(const std::string& name, const std::filesystem::path& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::path(name).is_absolute() && fs::is_regular_file(dir / name, ec)) return dir / name;
    try {
        return resolve_bsdf_path(name);  // as given, or on RAYPATH
    } catch (const InputError&) {
        return {};
    }
}

std::shared_ptr<const Bsdf> BsdfFiles::load(const std::filesystem::path& path, const FileLoc& loc) {
    std::error_code ec;
    const std::string key = std::filesystem::weakly_canonical(path, ec).string();
    const auto it = files_.find(key);
    if (it != files_.end()) return it->second;
    BsdfDocument doc;
    try {
        doc = read_bsdf_document(path.string());
    } catch (const InputError& e) {
        throw InputError(loc, std::string("BSDF file: ") + e.what());
    }
    bool has = false;
    std::set<std::string> bands;
    for (const DataBlock& b : doc.blocks) {
        const Spectrum s = b.spectrum;
        if (s == spectrum_ || (spectrum_ == Spectrum::Visible && s == Spectrum::CieY)) has = true;
        const std::string_view k = spectrum_keyword(s);
        bands.insert(k.empty() ? "unnamed" : std::string(k));
    }
    if (!has) {
        std::string list;
        for (const std::string& b : bands) list += (list.empty() ? "" : ", ") + b;
        throw InputError(loc, path.string() + " has no " + band_ + " data to trace (its bands: " +
                                  (list.empty() ? "none" : list) + ")");
    }
    std::shared_ptr<const Bsdf> b;
    try {
        b = std::make_shared<const Bsdf>(doc, spectrum_);
    } catch (const InputError& e) {
        throw InputError(loc, std::string("BSDF file: ") + e.what());
    }
    files_.emplace(key, b);
    return b;
}

std::shared_ptr<const BsdfLayer> read_bsdf_material(bool aperture, const std::string& id,
                                                    const std::vector<std::string>& s, const std::vector<double>& r,
                                                    const FileLoc& loc, const std::filesystem::path& dir,
                                                    const Transform& xf, BsdfFiles& files) {
    const std::string type = aperture ? "aBSDF" : "BSDF";
    const std::size_t first = aperture ? 0 : 1;  // index of the file name
    if (s.size() < first + 5)
        throw InputError(loc, type + " '" + id + "' needs " + std::to_string(first + 5) +
                                  " or more string arguments (" + (aperture ? "" : "thick ") +
                                  "BSDFfile ux uy uz funcfile [transform]), got " + std::to_string(s.size()));
    if (r.size() > 9 || r.size() % 3)
        throw InputError(loc, type + " '" + id + "' needs 0, 3, 6 or 9 real arguments, got " +
                                  std::to_string(r.size()));
    for (double v : r)
        if (v < 0) throw InputError(loc, type + " '" + id + "': negative extra diffuse component");
    // The function file, its constants, and the transform after it.
    std::map<std::string, std::string> defs;
    const std::string& funcfile = s[first + 4];
    if (funcfile != ".") {
        const std::filesystem::path f = find_auxiliary(funcfile, dir);
        if (f.empty())
            throw InputError(loc, type + " '" + id + "': function file '" + funcfile +
                                      "' not found (next to the scene or on RAYPATH)");
        const FileLoc floc{f.string(), 0};
        try {
            defs = read_cal_definitions(detail::read_text(f, loc), floc);
        } catch (const InputError& e) {
            throw InputError(loc, type + " '" + id + "': function file " + e.what());
        }
    }
    Transform t;
    if (s.size() > first + 5) {
        const std::vector<std::string> targs(s.begin() + long(first + 5), s.end());
        const XfSpec spec = parse_xf(targs, loc);
        const auto inst = spec.instances();
        if (inst.size() != 1) throw InputError(loc, type + " '" + id + "': an array (-a) cannot transform a material");
        t = inst.front().transform;
    }
    t = t.then(xf);
    BsdfLayerParams p;
    p.aperture = aperture;
    p.file = s[first];
    if (!aperture) {
        // m_bsdf.c: |thickness| <= FTINY is 0 (no proxy), before any scaling.
        const double th = eval_constant(s[0], defs, loc, type + " '" + id + "' thickness");
        p.thickness = std::fabs(th) <= 1e-6 ? 0.0 : th * t.scale;
    }
    Vec3 up;
    for (int k = 0; k < 3; ++k)
        up[k] = eval_constant(s[first + 1 + std::size_t(k)], defs, loc, type + " '" + id + "' up vector component");
    if (!(length(up) > 0)) throw InputError(loc, type + " '" + id + "': the up vector is zero");
    p.up = {t.m[0][0] * up.x + t.m[0][1] * up.y + t.m[0][2] * up.z, t.m[1][0] * up.x + t.m[1][1] * up.y + t.m[1][2] * up.z,
            t.m[2][0] * up.x + t.m[2][1] * up.y + t.m[2][2] * up.z};
    p.front_r = rgb_at(r, 0);
    p.back_r = rgb_at(r, 3);
    p.trans = rgb_at(r, 6);
    p.path = find_auxiliary(p.file, dir);
    if (p.path.empty())
        throw InputError(loc, type + " '" + id + "': BSDF file '" + p.file +
                                  "' not found (next to the scene or on RAYPATH)");
    return std::make_shared<const BsdfLayer>(files.load(p.path, loc), p);
}

Material bsdf_material(const std::string& id, std::shared_ptr<const BsdfLayer> layer) {
    const Bsdf& b = layer->bsdf();
    const BsdfLayerParams& p = layer->params();
    MgfMaterial g;
    g.rd = std::min(1.0, b.hemi_hemi(BlockDirection::ReflectionBack) + luminance(p.front_r));
    const double t = b.has_block(BlockDirection::TransmissionBack) ? b.hemi_hemi(BlockDirection::TransmissionBack)
                                                                   : b.hemi_hemi(BlockDirection::TransmissionFront);
    g.td = std::min(1.0 - g.rd, t + luminance(p.trans));
    return Material::bsdf_file(id, std::move(layer), g);
}

void check_bsdf_frames(const Scene& scene, std::array<std::uint32_t, 2> mat, std::size_t first, const FileLoc& loc,
                       const std::string& type, const std::string& id) {
    for (std::uint32_t k : mat) {
        const BsdfLayer* layer = k == kInvisibleMaterial ? nullptr : scene.materials[k].layer();
        if (!layer) continue;
        for (std::size_t t = first; t < scene.triangles.size(); ++t) {
            Frame f;
            if (layer->frame(scene.normal(std::uint32_t(t)), f)) continue;
            const Vec3 u = layer->params().up;
            std::ostringstream m;
            m << type << " '" << id << "': the up vector (" << u.x << " " << u.y << " " << u.z << ") of BSDF material '"
              << scene.materials[k].name() << "' is parallel to its normal; give an up vector in the surface's plane";
            throw InputError(loc, m.str());
        }
    }
}

}  // namespace bsdf::radiance_internal
