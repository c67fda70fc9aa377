// Radiance scene input; syntax and material semantics in spec/mgf-subset.md §11-12.
#include <libgen/io/radiance_reader.h>

#include "radiance_bsdf_material.h"

#include "text_io.h"

#include <libgen/io/radiance_genblinds.h>
#include <libgen/scene/polygon.h>
#include <libgen/scene/xform.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace bsdf {

namespace {

using detail::read_text;

std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

// Runs `cmd` with /bin/sh in `dir`; returns its standard output. Throws InputError
// naming the missing program when the shell reports one.
std::string run_command(const std::string& cmd, const std::filesystem::path& dir, const FileLoc& loc) {
    char errname[] = "/tmp/fastbsdf-cmd-XXXXXX";
    const int fd = mkstemp(errname);
    if (fd < 0) throw InputError(loc, "cannot create a temporary file for '!" + cmd + "'");
    close(fd);
    const std::string full = "cd " + shell_quote(dir.empty() ? "." : dir.string()) + " && ( " + cmd + " ) 2> " +
                             shell_quote(errname);
    FILE* p = popen(full.c_str(), "r");
    if (!p) {
        std::remove(errname);
        throw InputError(loc, "cannot run command '!" + cmd + "'");
    }
    std::string out;
    char buf[65536];
    std::size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    const int st = pclose(p);
    std::string err;
    {
        std::ifstream ef(errname);
        std::ostringstream s;
        s << ef.rdbuf();
        err = s.str();
    }
    std::remove(errname);
    const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    // sh reports "sh: 1: name: not found" (dash) or "name: command not found" (bash).
    std::vector<std::string> missing;
    static const std::regex re1(R"(([^\s:]+): not found)"), re2(R"(([^\s:]+): command not found)");
    for (const auto* re : {&re2, &re1})
        for (std::sregex_iterator it(err.begin(), err.end(), *re), end; it != end; ++it) {
            const std::string name = (*it)[1];
            if (std::find(missing.begin(), missing.end(), name) == missing.end()) missing.push_back(name);
        }
    std::stable_sort(missing.begin(), missing.end(), [&](const std::string& a, const std::string& b) {
        return cmd.find(a) < cmd.find(b);  // in the order the command line names them
    });
    if (!missing.empty() || code == 127) {
        std::string names;
        for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
        throw InputError(loc, "command not found: " + (names.empty() ? cmd : names) + " (in '!" + cmd +
                                  "'; install Radiance or expand the command's output into the file)");
    }
    if (code != 0) {
        std::string e = err.substr(0, 400);
        while (!e.empty() && (e.back() == '\n' || e.back() == '\r')) e.pop_back();
        throw InputError(loc, "command '!" + cmd + "' failed with status " + std::to_string(code) +
                                  (e.empty() ? "" : ": " + e));
    }
    return out;
}

// A word scanner with line numbers; '#' starts a comment to the end of the line.
class Scanner {
public:
    Scanner(const std::string& text, std::string file) : s_(text), file_(std::move(file)) {}
    bool at_end() {
        skip();
        return i_ >= s_.size();
    }
    FileLoc loc() {
        skip();
        return {file_, line_};
    }
    char peek() {
        skip();
        return i_ < s_.size() ? s_[i_] : '\0';
    }
    std::string word(const char* what) {
        skip();
        if (i_ >= s_.size()) throw InputError({file_, line_}, std::string("unexpected end of file, expected ") + what);
        const std::size_t b = i_;
        while (i_ < s_.size() && !std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
        return s_.substr(b, i_ - b);
    }
    // The rest of a `!` line, with backslash-newline continuations joined.
    std::string command_line() {
        skip();
        ++i_;  // '!'
        std::string c;
        while (i_ < s_.size() && s_[i_] != '\n') {
            if (s_[i_] == '\\' && i_ + 1 < s_.size() && (s_[i_ + 1] == '\n' || s_[i_ + 1] == '\r')) {
                i_ += 1;
                if (s_[i_] == '\r' && i_ + 1 < s_.size() && s_[i_ + 1] == '\n') ++i_;
                ++i_;
                ++line_;
                c += ' ';
                continue;
            }
            if (s_[i_] != '\r') c += s_[i_];
            ++i_;
        }
        return c;
    }

private:
    void skip() {
        while (i_ < s_.size()) {
            const char c = s_[i_];
            if (c == '\n') {
                ++line_;
                ++i_;
            } else if (std::isspace(static_cast<unsigned char>(c))) {
                ++i_;
            } else if (c == '#') {
                while (i_ < s_.size() && s_[i_] != '\n') ++i_;
            } else {
                break;
            }
        }
    }
    const std::string& s_;
    std::string file_;
    std::size_t i_ = 0;
    long line_ = 1;
};

const std::set<std::string> kPatternTypes = {
    "texfunc", "texdata", "colorfunc", "brightfunc", "colordata", "brightdata", "colorpict", "colortext",
    "brighttext", "specfunc", "specdata", "specpict", "spectrum"};
const std::set<std::string> kOtherMaterials = {
    "light", "glow", "spotlight", "trans2", "plasfunc", "metfunc", "transfunc", "plasdata", "metdata",
    "transdata", "BRTDfunc", "ashik2", "WGMDfunc", "interface", "mixfunc", "mixdata", "mixpict",
    "mixtext", "antimatter", "prism1", "prism2", "mist"};

struct Modifier {
    enum Kind { material, pattern, other } kind = material;
    std::uint32_t index = kInvisibleMaterial;  // scene material (front side) for kind material/other
    std::uint32_t back = kInvisibleMaterial;   // back side: = index, except mgf2rad's one-sided mixfunc
};

class RadianceReader {
public:
    explicit RadianceReader(const ReadOptions& o) : opt_(o), bsdf_files_(o.spectrum, o.band) {}
    Scene scene;

    void read(const std::string& text, const std::string& name, const std::filesystem::path& dir, int depth = 0) {
        Scanner sc(text, name);
        const std::filesystem::path outer = dir_;
        dir_ = dir;
        while (!sc.at_end()) {
            if (sc.peek() == '!') {
                const FileLoc loc = sc.loc();
                const std::string cmd = sc.command_line();
                if (!opt_.allow_commands) throw InputError(loc, "commands are disabled here: '!" + cmd + "'");
                if (depth > 16) throw InputError(loc, "commands nested too deeply");
                std::vector<std::string> words, gen;
                if (genblinds_pipeline(cmd, gen, words) &&
                    (!installed("genblinds") || (!words.empty() && !installed("xform")))) {
                    warn_once("builtin-genblinds", loc.str() + ": Radiance's genblinds" +
                                                       (installed("genblinds") ? std::string(" | xform") : "") +
                                                       " is not installed; '!" + cmd +
                                                       "' and later such commands expanded by the built-in ones");
                    std::string text;
                    try {
                        text = radiance_genblinds(std::vector<std::string>(gen.begin() + 1, gen.end()));
                    } catch (const UsageError& e) {
                        throw InputError(loc, std::string(e.what()) + " (in '!" + cmd + "')");
                    }
                    const std::string label = loc.str() + ": output of '!" + cmd + "'";
                    if (words.empty()) read(text, label, dir, depth + 1);
                    else builtin_xform(words, dir, loc, depth, &text, label);
                    continue;
                }
                if (simple_xform(cmd, words) && !installed("xform")) {
                    warn_once("builtin-xform", loc.str() + ": Radiance's xform is not installed; '!" + cmd +
                                                   "' and later xform commands expanded by the built-in xform");
                    builtin_xform(words, dir, loc, depth);
                    continue;
                }
                const std::string out = run_command(cmd, dir, loc);
                read(out, loc.str() + ": output of '!" + cmd + "'", dir, depth + 1);
                continue;
            }
            primitive(sc);
        }
        dir_ = outer;
    }

private:
    const ReadOptions& opt_;
    radiance_internal::BsdfFiles bsdf_files_;  // BSDF / aBSDF files, each loaded once
    std::filesystem::path dir_;                // folder of the file being read
    std::map<std::string, Modifier> mods_;
    std::set<std::string> warned_;
    // The built-in xform's state for the file being read (identity at top level).
    struct XformState {
        Transform t;
        bool invert = false;      // -I, toggled again by mirroring
        std::string modifier;     // -m: surfaces take this modifier
        std::string prefix;       // -n: object names get this prefix
        std::string suffix;       // -a: copy k of an array appends ".k"
    };
    std::vector<XformState> xs_{XformState{}};
    std::map<std::string, bool> installed_;  // Radiance programs found on PATH

    bool installed(const std::string& program) {
        auto it = installed_.find(program);
        if (it != installed_.end()) return it->second;
        FILE* p = popen(("command -v " + program + " >/dev/null 2>&1 && echo yes").c_str(), "r");
        char buf[8] = {0};
        if (p) {
            if (!fgets(buf, sizeof buf, p)) buf[0] = 0;
            pclose(p);
        }
        return installed_[program] = buf[0] == 'y';
    }

    // "genblinds args" or "genblinds args | xform options" (no other shell
    // syntax): gen gets genblinds' words, xf xform's (empty without the pipe).
    static bool genblinds_pipeline(const std::string& cmd, std::vector<std::string>& gen,
                                   std::vector<std::string>& xf) {
        if (cmd.find_first_of(";&<>`$(){}*?~\\\"'") != std::string::npos) return false;
        const std::size_t bar = cmd.find('|');
        if (bar != std::string::npos && cmd.find('|', bar + 1) != std::string::npos) return false;
        gen.clear();
        xf.clear();
        std::istringstream g(cmd.substr(0, bar));
        for (std::string w; g >> w;) gen.push_back(w);
        if (gen.empty() || gen[0] != "genblinds") return false;
        if (bar == std::string::npos) return true;
        std::istringstream x(cmd.substr(bar + 1));
        for (std::string w; x >> w;) xf.push_back(w);
        return !xf.empty() && xf[0] == "xform";
    }

    // A plain "xform [options] file.." command (no shell syntax) can be expanded here
    // when Radiance's xform is not installed (spec/mgf-subset.md §11).
    static bool simple_xform(const std::string& cmd, std::vector<std::string>& words) {
        if (cmd.find_first_of("|;&<>`$(){}*?~\\\"'") != std::string::npos) return false;
        std::istringstream ss(cmd);
        words.clear();
        for (std::string w; ss >> w;) words.push_back(w);
        return !words.empty() && words[0] == "xform";
    }

    // With `input`, xform reads it as its standard input when no file is named.
    void builtin_xform(const std::vector<std::string>& w, const std::filesystem::path& dir, const FileLoc& loc,
                       int depth, const std::string* input = nullptr, const std::string& input_name = {}) {
        XformState st = xs_.back();
        std::vector<std::string> targs;
        std::size_t i = 1;
        for (; i < w.size() && w[i].size() > 1 && w[i][0] == '-'; ++i) {
            const std::string& a = w[i];
            auto arg = [&](int n) {
                if (i + std::size_t(n) >= w.size()) throw InputError(loc, "xform option " + a + " needs a value");
            };
            if (a == "-n") { arg(1); st.prefix = w[++i] + "."; }
            else if (a == "-m") { arg(1); st.modifier = w[++i]; }
            else if (a == "-I") st.invert = !st.invert;
            else if (a == "-e" || a == "-c") {}
            else if (a == "-t") { arg(3); targs.insert(targs.end(), {a, w[i + 1], w[i + 2], w[i + 3]}); i += 3; }
            else if (a == "-rx" || a == "-ry" || a == "-rz" || a == "-s" || a == "-i" || a == "-a") {
                arg(1);
                targs.insert(targs.end(), {a, w[i + 1]});
                ++i;
            } else if (a == "-mx" || a == "-my" || a == "-mz") targs.push_back(a);
            else throw InputError(loc, "built-in xform: unsupported option '" + a + "'");
        }
        if (i >= w.size() && !input)
            throw InputError(loc, "built-in xform: no input file (standard input is not supported)");
        const XfSpec spec = parse_xf(targs, loc);
        for (const XfInstance& inst : spec.instances()) {
            XformState s = st;
            s.t = inst.transform.then(st.t);  // this xform acts first, the enclosing one after
            for (int k : inst.index) {
                s.suffix += '.';
                s.suffix += std::to_string(k);
            }
            xs_.push_back(s);
            if (i >= w.size()) read(*input, input_name, dir, depth + 1);
            for (std::size_t f = i; f < w.size(); ++f) {
                std::filesystem::path p = w[f];
                if (p.is_relative()) p = dir / p;
                const std::string text = read_text(p, loc);
                read(text, p.string(), p.parent_path(), depth + 1);
            }
            xs_.pop_back();
        }
    }

    void warn_once(const std::string& key, const std::string& msg) {
        if (warned_.insert(key).second) opt_.warning(msg);
    }

    struct Args {
        std::vector<std::string> s;
        std::vector<double> r;
    };

    static Args args(Scanner& sc, const FileLoc& loc) {
        Args a;
        const long ns = parse_integer(sc.word("string count"), sc.loc(), "string argument count");
        if (ns < 0) throw InputError(loc, "negative argument count");
        for (long i = 0; i < ns; ++i) a.s.push_back(sc.word("string argument"));
        const long ni = parse_integer(sc.word("integer count"), sc.loc(), "integer argument count");
        if (ni < 0) throw InputError(loc, "negative argument count");
        for (long i = 0; i < ni; ++i) sc.word("integer argument");
        const long nr = parse_integer(sc.word("real count"), sc.loc(), "real argument count");
        if (nr < 0) throw InputError(loc, "negative argument count");
        for (long i = 0; i < nr; ++i) {
            const FileLoc l = sc.loc();
            a.r.push_back(parse_number(sc.word("real argument"), l, "real argument"));
        }
        return a;
    }

    static void need_reals(const Args& a, std::initializer_list<std::size_t> counts, const std::string& type,
                           const FileLoc& loc) {
        for (std::size_t c : counts)
            if (a.r.size() == c) return;
        std::string want;
        for (std::size_t c : counts) want += (want.empty() ? "" : " or ") + std::to_string(c);
        throw InputError(loc, type + " needs " + want + " real arguments, got " + std::to_string(a.r.size()));
    }

    // Material of a surface's modifier; patterns/textures are skipped over.
    std::array<std::uint32_t, 2> surface_material(const std::string& mod, const FileLoc& loc) {
        if (mod == "void") return {kInvisibleMaterial, kInvisibleMaterial};
        const auto it = mods_.find(mod);
        if (it == mods_.end()) throw InputError(loc, "undefined modifier '" + mod + "'");
        if (it->second.kind == Modifier::pattern)
            throw InputError(loc, "surface modifier '" + mod + "' is a pattern or texture, not a material");
        return {it->second.index, it->second.back};
    }

    void check_modifier(const std::string& mod, const FileLoc& loc) {
        if (mod != "void" && !mods_.count(mod)) throw InputError(loc, "undefined modifier '" + mod + "'");
        if (mod != "void" && mods_[mod].kind == Modifier::pattern)
            warn_once("pattern-use:" + mod, loc.str() + ": pattern/texture '" + mod + "' ignored");
    }

    void define(const std::string& id, Material m) {
        const std::uint32_t i = scene.add_material(std::move(m));
        mods_[id] = {Modifier::material, i, i};
    }

    static std::string object_name(const std::string& id) {
        const auto dot = id.rfind('.');
        return dot == std::string::npos || dot == 0 ? id : id.substr(0, dot);
    }

    void add_loops(std::vector<Loop> loops, std::array<std::uint32_t, 2> mat, const std::string& id, const FileLoc& loc,
                   const std::string& type) {
        const XformState& xs = xs_.back();
        const std::uint32_t obj = scene.object_index(xs.prefix + object_name(id) + xs.suffix);
        const bool flip = xs.t.mirrored != xs.invert;
        for (Loop& l : loops) {
            for (Vec3& p : l) p = xs.t.point(p);
            if (flip) std::reverse(l.begin(), l.end());
            const PolygonInfo info = analyse_polygon(l);
            if (info.degenerate()) {
                opt_.warning(loc.str() + ": degenerate " + type + " '" + id + "' (no area) skipped");
                continue;
            }
            if (info.nonplanar(opt_.planarity_tolerance)) {
                std::ostringstream s;
                s << loc.str() << ": non-planar " << type << " '" << id << "' (deviation " << info.max_deviation
                  << " of extent " << info.extent << "), triangulated";
                opt_.warning(s.str());
            }
            check_face_limit(scene, opt_, loc);
            std::vector<std::uint32_t> idx;
            idx.reserve(l.size());
            for (Vec3 p : l) idx.push_back(scene.add_vertex(p));
            const std::size_t first = scene.triangles.size();
            scene.add_face(idx, mat[0], mat[1], obj);
            radiance_internal::check_bsdf_frames(scene, mat, first, loc, type, id);
        }
    }

    void primitive(Scanner& sc) {
        const FileLoc loc = sc.loc();
        std::string mod = sc.word("modifier");
        const std::string type = sc.word("primitive type");
        static const std::set<std::string> kSurfaces = {"polygon", "sphere", "bubble", "cylinder", "tube",
                                                        "cone", "cup", "ring"};
        if (!xs_.back().modifier.empty() && kSurfaces.count(type)) mod = xs_.back().modifier;
        const std::string id = sc.word("identifier");
        if (type == "alias") {
            // mod alias newname oldname
            const FileLoc l2 = sc.loc();
            const std::string old = sc.word("aliased name");
            if (old == "void") {
                mods_[id] = {Modifier::material, kInvisibleMaterial, kInvisibleMaterial};
                return;
            }
            const auto it = mods_.find(old);
            if (it == mods_.end()) throw InputError(l2, "undefined modifier '" + old + "' in alias '" + id + "'");
            mods_[id] = it->second;
            return;
        }
        const Args a = args(sc, loc);
        if (surface(type, mod, id, a, loc) || material(type, mod, id, a, loc) || other_modifier(type, mod, id, a, loc))
            return;
        throw InputError(loc, "unknown primitive type '" + type + "' (identifier '" + id + "')");
    }

    // Surfaces (polygon, the curved primitives, refused frozen geometry). False for any other type.
    bool surface(const std::string& type, const std::string& mod, const std::string& id, const Args& a, const FileLoc& loc) {
        auto v3 = [&](std::size_t i) { return Vec3{a.r[i], a.r[i + 1], a.r[i + 2]}; };
        const double tol = opt_.area_tolerance;
        if (type == "polygon") {
            if (a.r.size() < 9 || a.r.size() % 3)
                throw InputError(loc, "polygon '" + id + "' needs 3n >= 9 real arguments, got " +
                                          std::to_string(a.r.size()));
            const auto m = surface_material(mod, loc);
            Loop l;
            for (std::size_t i = 0; i < a.r.size(); i += 3) l.push_back(v3(i));
            add_loops({l}, m, id, loc, "polygon");
        } else if (type == "sphere" || type == "bubble") {
            need_reals(a, {4}, type, loc);
            const auto m = surface_material(mod, loc);
            const double r = a.r[3];
            if (r == 0) { opt_.warning(loc.str() + ": " + type + " '" + id + "' of radius 0 skipped"); return true; }
            add_loops(tessellate_sphere(v3(0), std::fabs(r), (type == "bubble") != (r < 0), tol), m, id, loc, type);
        } else if (type == "cylinder" || type == "tube") {
            need_reals(a, {7}, type, loc);
            const auto m = surface_material(mod, loc);
            const double r = a.r[6];
            if (r == 0 || v3(0) == v3(3)) throw InputError(loc, type + " '" + id + "' is degenerate");
            add_loops(tessellate_cone(v3(0), v3(3), std::fabs(r), std::fabs(r), (type == "tube") != (r < 0), tol), m,
                      id, loc, type);
        } else if (type == "cone" || type == "cup") {
            need_reals(a, {8}, type, loc);
            const auto m = surface_material(mod, loc);
            const double r0 = a.r[6], r1 = a.r[7];
            if ((r0 < 0 && r1 > 0) || (r0 > 0 && r1 < 0) || (r0 == 0 && r1 == 0) || v3(0) == v3(3))
                throw InputError(loc, type + " '" + id + "' has bad radii or coincident end points");
            const bool neg = r0 < 0 || r1 < 0;
            add_loops(tessellate_cone(v3(0), v3(3), std::fabs(r0), std::fabs(r1), (type == "cup") != neg, tol), m, id,
                      loc, type);
        } else if (type == "ring") {
            need_reals(a, {8}, type, loc);
            const auto m = surface_material(mod, loc);
            double r0 = a.r[6], r1 = a.r[7];
            if (r0 > r1) std::swap(r0, r1);
            if (r0 < 0 || r0 == r1 || !(length(v3(3)) > 0))
                throw InputError(loc, "ring '" + id + "' needs distinct non-negative radii and a normal");
            add_loops(tessellate_ring(v3(0), v3(3), r0, r1, tol), m, id, loc, type);
        } else if (type == "instance" || type == "mesh") {
            throw InputError(loc, type + " '" + id + "' is not supported (frozen geometry); give the surfaces instead");
        } else {
            return false;
        }
        return true;
    }

    // Materials of spec/mgf-subset.md §12. False for any other type.
    bool material(const std::string& type, const std::string& mod, const std::string& id, const Args& a, const FileLoc& loc) {
        if (type == "plastic" || type == "metal") {
            check_modifier(mod, loc);
            need_reals(a, {5}, type, loc);
            const Rgb c{a.r[0], a.r[1], a.r[2]};
            define(id, type == "plastic" ? Material::plastic(id, c, a.r[3], a.r[4]) : Material::metal(id, c, a.r[3], a.r[4]));
        } else if (type == "plastic2" || type == "metal2") {
            check_modifier(mod, loc);
            need_reals(a, {6}, type, loc);
            warn_once("aniso", loc.str() + ": " + type + " '" + id + "' treated as isotropic (mean roughness)");
            const Rgb c{a.r[0], a.r[1], a.r[2]};
            const double r = 0.5 * (a.r[4] + a.r[5]);
            define(id, type == "plastic2" ? Material::plastic(id, c, a.r[3], r) : Material::metal(id, c, a.r[3], r));
        } else if (type == "trans") {
            check_modifier(mod, loc);
            need_reals(a, {7}, type, loc);
            define(id, Material::trans(id, {a.r[0], a.r[1], a.r[2]}, a.r[3], a.r[4], a.r[5], a.r[6]));
        } else if (type == "glass") {
            check_modifier(mod, loc);
            need_reals(a, {3, 4}, type, loc);
            define(id, Material::glass(id, {a.r[0], a.r[1], a.r[2]}, a.r.size() == 4 ? a.r[3] : 1.52));
        } else if (type == "dielectric") {
            check_modifier(mod, loc);
            need_reals(a, {5}, type, loc);
            if (a.r[4] != 0) warn_once("hartmann", loc.str() + ": dielectric Hartmann constant ignored");
            define(id, Material::dielectric(id, {a.r[0], a.r[1], a.r[2]}, a.r[3]));
        } else if (type == "BSDF" || type == "aBSDF") {
            check_modifier(mod, loc);
            define(id, radiance_internal::bsdf_material(
                           id, radiance_internal::read_bsdf_material(type == "aBSDF", id, a.s, a.r, loc, dir_,
                                                                     xs_.back().t, bsdf_files_)));
        } else if (type == "mirror") {
            check_modifier(mod, loc);
            need_reals(a, {3}, type, loc);
            if (!a.s.empty()) {
                // The alternate material shades nearly every ray in BSDF generation (§12.5).
                if (a.s[0] == "void") {
                    mods_[id] = {Modifier::material, kInvisibleMaterial, kInvisibleMaterial};
                } else {
                    const auto it = mods_.find(a.s[0]);
                    if (it == mods_.end()) throw InputError(loc, "undefined alternate material '" + a.s[0] + "'");
                    mods_[id] = it->second;
                }
                warn_once("mirror-alt", loc.str() + ": mirror '" + id + "' uses its alternate material '" + a.s[0] + "'");
                return true;
            }
            define(id, Material::mirror(id, {a.r[0], a.r[1], a.r[2]}));
        } else {
            return false;
        }
        return true;
    }

    // Patterns, mixfunc, illum and the unsupported material types. False for any other type.
    bool other_modifier(const std::string& type, const std::string& mod, const std::string& id, const Args& a, const FileLoc& loc) {
        if (kPatternTypes.count(type)) {
            check_modifier(mod, loc);
            warn_once("pattern:" + type, loc.str() + ": " + type + " '" + id + "' ignored (patterns and textures are not supported)");
            mods_[id] = {Modifier::pattern, kInvisibleMaterial, kInvisibleMaterial};
        } else if (type == "mixfunc" && a.s.size() == 4 && (a.s[2] == "if(Rdot,1,0)" || a.s[2] == "if(Rdot,1,-1)") &&
                   a.s[3] == ".") {
            // mgf2rad's one-sided material (mgf-subset.md §9 item 6, §12.1): the first
            // modifier on the front (Rdot > 0), the second behind.
            check_modifier(mod, loc);
            const auto front = surface_material(a.s[0], loc), back = surface_material(a.s[1], loc);
            mods_[id] = {Modifier::material, front[0], back[1]};
        } else if (type == "illum") {
            // No light sources in BSDF generation: an illum is its alternate material,
            // or invisible without one (rad2mgf's reading, §10).
            check_modifier(mod, loc);
            if (a.s.empty() || a.s[0] == "void") {
                mods_[id] = {Modifier::material, kInvisibleMaterial, kInvisibleMaterial};
            } else {
                const auto alt = surface_material(a.s[0], loc);
                mods_[id] = {Modifier::material, alt[0], alt[1]};
            }
        } else if (kOtherMaterials.count(type)) {
            check_modifier(mod, loc);
            opt_.warning(loc.str() + ": material type " + type + " of '" + id + "' is not supported; it absorbs");
            const std::uint32_t i = scene.add_material(Material::plastic(id, Rgb{}, 0, 0));
            mods_[id] = {Modifier::other, i, i};
        } else {
            return false;
        }
        return true;
    }
};

}  // namespace

Scene read_radiance_string(const std::string& text, const std::string& name, const ReadOptions& options,
                           const std::filesystem::path& dir) {
    RadianceReader r(options);
    r.read(text, name, dir);
    return std::move(r.scene);
}

Scene read_radiance(const std::vector<std::filesystem::path>& files, const ReadOptions& options) {
    RadianceReader r(options);
    for (const auto& file : files) {
        const std::string text = read_text(file, FileLoc{file.string(), 0});
        const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
        r.read(text, file.string(), dir);
    }
    return std::move(r.scene);
}

Scene read_radiance(const std::filesystem::path& file, const ReadOptions& options) {
    return read_radiance(std::vector<std::filesystem::path>{file}, options);
}

}  // namespace bsdf
