#include <libgen/job/genbsdf_options.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <libreduce/core/keyword.h>
#include <libreduce/xml/bsdf_document.h>

namespace bsdf::job {

namespace {

std::string fmt_word(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

bool parse_double(const char* s, double& v) {
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s, &end);
    return end != s && *end == '\0' && errno == 0 && std::isfinite(v);
}

bool parse_long(const char* s, long long& v) {
    char* end = nullptr;
    errno = 0;
    v = std::strtoll(s, &end, 10);
    return end != s && *end == '\0' && errno == 0;
}

bool is_integer_word(const char* s) {
    long long v;
    return parse_long(s, v);
}

// rcontrib's (and rtrace's) option names, which -r accepts; a boolean one may
// carry a + or - suffix (-I+, -u-). Anything else is refused: a misspelt option
// silently ignored would change nothing the user can see.
bool rcontrib_option(std::string w) {
    if (w.size() > 2 && (w.back() == '+' || w.back() == '-')) w.pop_back();
    static const char* const known[] = {
        "-ab", "-aa", "-ad", "-ar", "-as", "-av", "-aw", "-ai", "-ae", "-aI", "-aE", "-af", "-ap", "-lr", "-lw",
        "-ss", "-st", "-sj", "-dc", "-dj", "-dp", "-dr", "-ds", "-dt", "-dv", "-ma", "-me", "-mg", "-ms", "-pa",
        "-pj", "-pm", "-pd", "-ps", "-pt", "-i",  "-I",  "-u",  "-w",  "-h",  "-V",  "-c",  "-x",  "-y",  "-n",
        "-e",  "-f",  "-o",  "-b",  "-bn", "-M",  "-m",  "-p",  "-fa", "-fd", "-ff", "-fc", "-faa", "-fad",
        "-faf", "-fda", "-fdd", "-fdf", "-ffa", "-ffd", "-fff", "-co", "-ld", "-tc", "-ti", "-te", "-am", "-aC"};
    for (const char* k : known)
        if (w == k || (w[0] == '+' && w.substr(1) == std::string(k).substr(1))) return true;
    return false;
}

// The words of -r's argument, with every @FILE replaced by the words of FILE (as
// rcontrib's expandarg reads them: white-space separated, nested @ files too).
void ropt_words(const std::string& text, std::vector<std::string>& out, int depth, const std::string& from) {
    std::istringstream in(text);
    for (std::string t; in >> t;) {
        if (t.size() > 1 && t[0] == '@') {
            const std::string file = t.substr(1);
            if (depth >= 16) throw Usage{"-r " + t + ": @ files nested more than 16 deep (a file that includes itself?)"};
            std::ifstream f(file);
            if (!f) throw Usage{"-r " + t + (from.empty() ? "" : " (in " + from + ")") + ": cannot open '" + file +
                                "': " + std::strerror(errno)};
            std::stringstream body;
            body << f.rdbuf();
            // Radiance's option files may hold # comments.
            std::string clean, line;
            for (std::istringstream lines(body.str()); std::getline(lines, line);)
                clean += line.substr(0, line.find('#')) + "\n";
            std::vector<std::string> words;
            ropt_words(clean, words, depth + 1, file);
            for (const std::string& x : words)
                if ((x[0] == '-' || x[0] == '+') && x.size() > 1 && !std::isdigit((unsigned char)x[1]) && x[1] != '.' &&
                    !rcontrib_option(x))
                    throw Usage{"-r @" + file + ": '" + x + "' is not an rcontrib option"};
            out.insert(out.end(), words.begin(), words.end());
        } else {
            out.push_back(t);
        }
    }
}

// -r "ropts": the tracing options we support, rcontrib's names (genbsdf.md §7).
void parse_ropts(const std::string& text, Options& o) {
    std::vector<std::string> w;
    ropt_words(text, w, 0, "");
    for (std::size_t i = 0; i < w.size(); ++i) {
        auto num = [&](double& v) {
            if (i + 1 >= w.size() || !parse_double(w[i + 1].c_str(), v))
                throw Usage{"-r option " + w[i] + " needs a number"};
            ++i;
        };
        double v;
        if (w[i] == "-ab") {
            num(v);
            o.gen.trace.max_diffuse = int(v);
        } else if (w[i] == "-lr") {
            num(v);
            // Radiance: N > 0 or N < 0 limits reflections to |N|; 0 means no limit.
            o.gen.trace.max_reflections = v == 0 ? 1000000 : int(std::fabs(v));
        } else if (w[i] == "-lw") {
            num(v);
            o.gen.trace.weight_cutoff = v;
        } else if (w[i] == "-st") {
            num(v);
            if (!(v >= 0))
                throw Usage{"-r option -st: the specular threshold must be 0 or more, not " + w[i]};
            o.specular_threshold = v;
        } else {
            if (!rcontrib_option(w[i])) throw Usage{"-r option '" + w[i] + "' is not an rcontrib option"};
            // Everything else belongs to rcontrib's irradiance caching / sampling,
            // which a photon sampler does not have; skip its arguments.
            std::string skipped = w[i];
            while (i + 1 < w.size() && (w[i + 1][0] != '-' || is_integer_word(w[i + 1].c_str()) ||
                                        std::isdigit((unsigned char)w[i + 1][1]) || w[i + 1][1] == '.'))
                skipped += " " + w[++i];
            o.warnings.push_back("-r option '" + skipped + "' is rcontrib-only and ignored");
        }
    }
}

// The words of argv, read left to right; value() takes the next one as an
// option's argument.
struct Args {
    int argc;
    char** argv;
    int i = 1;
    const char* value(const std::string& opt, const char* what) {
        if (i + 1 >= argc) throw Usage{"option " + opt + " needs " + what};
        return argv[++i];
    }
    const char* current() const { return argv[i]; }
};

// The long options (our additions, and -o); false for any other word.
bool long_option(const std::string& s, Args& a, Options& o) {
    if (s == "--help") throw Usage{""};
    if (s == "--quiet") { o.quiet = true; return true; }
    if (s == "-o" || s == "--output") { o.output = a.value(s, "a file name"); return true; }
    if (s == "--band") {
        BandOption b;
        const std::string name = a.value(s, "a band name and a file");
        b.file = a.value(s, "a band name and a file");
        for (const char* known : {"Visible", "Solar", "NIR", "IR"})
            if (bsdf::keyword_equals(name, known)) b.name = known;
        if (b.name.empty()) throw Usage{"--band takes Visible, Solar, NIR or IR, not '" + name + "'"};
        b.ir = b.name == "IR";
        b.spectrum = b.ir ? bsdf::Spectrum::Other : bsdf::parse_spectrum(b.name);
        for (const BandOption& c : o.bands)
            if (c.name == b.name) throw Usage{"band " + b.name + " given twice"};
        o.bands.push_back(std::move(b));
        return true;
    }
    if (s == "--conductivity") {
        double k;
        const char* v = a.value(s, "a conductivity in W/(m K)");
        if (!parse_double(v, k) || !(k > 0)) throw Usage{std::string("bad conductivity '") + v + "'"};
        o.conductivity_text = v;
        o.have_conductivity = true;
        return true;
    }
    if (s == "--part") {
        // --part K/N: one of N parts of the cells, for batch schedulers (issue 22).
        const std::string v = a.value(s, "K/N");
        const std::size_t slash = v.find('/');
        long k = 0, n = 0;
        char* e1 = nullptr;
        char* e2 = nullptr;
        if (slash != std::string::npos) {
            const std::string ks = v.substr(0, slash), ns = v.substr(slash + 1);
            k = std::strtol(ks.c_str(), &e1, 10);
            n = std::strtol(ns.c_str(), &e2, 10);
            if (ks.empty() || ns.empty() || *e1 || *e2) k = n = 0;
        }
        if (!(n >= 1 && k >= 1 && k <= n && n <= 100000))
            throw Usage{"bad --part '" + v + "': give K/N with 1 <= K <= N (part K of N)"};
        o.part_k = int(k);
        o.part_n = int(n);
        return true;
    }
    if (s == "--checkpoint") {
        o.checkpoint = a.value(s, "a folder");
        if (o.checkpoint.empty()) throw Usage{"--checkpoint needs a folder name"};
        return true;
    }
    if (s == "--target-error") {
        // A percentage: 1.5 is an F_rms of 0.015 in every block written.
        double v;
        const char* t = a.value(s, "a percentage");
        if (!parse_double(t, v) || std::isnan(v)) throw Usage{std::string("bad target error '") + t + "': not a number"};
        if (!(v > 0)) throw Usage{std::string("bad target error '") + t + "': it must be above 0 (a percentage)"};
        if (!(v < 100)) throw Usage{std::string("bad target error '") + t + "': it must be below 100 (a percentage)"};
        o.gen.target_error = v / 100;
        return true;
    }
    if (s == "--max-photons") {
        long long v;
        if (!parse_long(a.value(s, "a photon count"), v) || v < 1)
            throw Usage{std::string("bad photon count '") + a.current() + "'"};
        o.gen.max_photons = std::uint64_t(v);
        return true;
    }
    if (s == "--error-report") {
        o.error_report = a.value(s, "a file name");
        if (o.error_report.empty()) throw Usage{"--error-report needs a file name"};
        return true;
    }
    if (s == "--reduce") {
        const std::string r = a.value(s, "percentile or noise");
        if (r == "percentile") o.pkg.noise_reduce = false;
        else if (r == "noise") o.pkg.noise_reduce = true;
        else throw Usage{"--reduce takes percentile or noise, not '" + r + "'"};
        o.have_reduce = true;
        return true;
    }
    if (s == "--seed") {
        long long v;
        if (!parse_long(a.value(s, "a number"), v) || v < 0) throw Usage{std::string("bad seed '") + a.current() + "'"};
        o.gen.seed = std::uint64_t(v);
        return true;
    }
    if (s == "--split") {
        long long v;
        if (!parse_long(a.value(s, "a count"), v) || v < 0 || v > 100000)
            throw Usage{std::string("bad split count '") + a.current() + "'"};
        o.gen.trace.split = int(v);
        return true;
    }
    if (s == "--periodic") {
        const std::string p = a.value(s, "x, y or xy");
        if (p == "x") o.gen.trace.periodic = bsdf::periodic_x;
        else if (p == "y") o.gen.trace.periodic = bsdf::periodic_y;
        else if (p == "xy" || p == "yx") o.gen.trace.periodic = bsdf::periodic_xy;
        else throw Usage{"--periodic takes x, y or xy, not '" + p + "'"};
        return true;
    }
    if (s == "--klems") {
        const std::string k = a.value(s, "full, half or quarter");
        if (k == "full") o.gen.klems = bsdf::KlemsKind::Full;
        else if (k == "half") o.gen.klems = bsdf::KlemsKind::Half;
        else if (k == "quarter") o.gen.klems = bsdf::KlemsKind::Quarter;
        else throw Usage{"--klems takes full, half or quarter, not '" + k + "'"};
        return true;
    }
    if (s.rfind("--", 0) == 0) throw Usage{"unknown option " + s};
    return false;
}

// genBSDF's counts: -c Nsamp, -n Nproc; -t3/-t4 [N] and -t pctcull.
void count_option(const std::string& s, bool plus, Args& a, Options& o) {
    if (s[1] == 'c' || s[1] == 'n') {
        if (plus || s.size() != 2) throw Usage{"unknown option " + s};
        long long v;
        const bool samples = s[1] == 'c';
        if (!parse_long(a.value(s, samples ? "a sample count" : "a process count"), v) || v < 1)
            throw Usage{std::string(samples ? "bad sample count '" : "bad process count '") + a.current() + "'"};
        if (samples) o.gen.samples = std::uint64_t(v);
        else o.gen.threads = int(std::min<long long>(v, 4096));
        return;
    }
    if (plus) throw Usage{"unknown option " + s};
    if (s == "-t3" || s == "-t4") {
        o.gen.basis = s == "-t3" ? bsdf::BasisKind::tree3 : bsdf::BasisKind::tree4;
        o.gen.log2_res = 4;
        if (a.i + 1 < a.argc && is_integer_word(a.argv[a.i + 1])) o.gen.log2_res = std::atoi(a.argv[++a.i]);
    } else if (s == "-t") {
        double p;
        if (!parse_double(a.value(s, "a percentile"), p)) throw Usage{std::string("bad percentile '") + a.current() + "'"};
        if (p >= 100) throw Usage{"culling percentile must be less than 100"};
        o.pkg.percentile = p;
        o.have_percentile = true;
    } else {
        throw Usage{"unknown option " + s};
    }
}

// One genBSDF option word (leading - or +), by its first letter as genBSDF
// matches them.
void radiance_option(const std::string& s, Args& a, Options& o) {
    const bool plus = s[0] == '+';
    switch (s[1]) {
    case 'c':
    case 'n':
    case 't': count_option(s, plus, a, o); break;
    case 'r':
        // genBSDF's -recover DIR resumes from its own temporary files, which a
        // genbsdf run does not write: --checkpoint DIR is ours.
        if (s == "-recover")
            throw Usage{"-recover is not supported (genbsdf keeps no genBSDF temporary files): run with "
                        "--checkpoint DIR, and run the same command again to resume"};
        if (plus || s != "-r") throw Usage{"unknown option " + s};
        parse_ropts(a.value(s, "ray-tracing options"), o);
        break;
    case 'C': o.colour = plus; break;
    case 'a': o.pkg.reciprocity_average = plus; break;
    case 'f': o.gen.forward = plus; break;
    case 'b': o.gen.backward = plus; break;
    case 'm': o.mgf_input = plus; break;
    case 'g':
        try {
            o.pkg.unit = bsdf::canonical_unit(a.value(s, "a unit"));
        } catch (const bsdf::UsageError& e) {
            throw Usage{e.what()};
        }
        o.pkg.embed_geometry = plus;
        break;
    case 'd':
        if (plus) throw Usage{"unknown option " + s};
        for (int k = 0; k < 6; ++k)
            if (!parse_double(a.value(s, "six numbers"), o.dim[k]))
                throw Usage{std::string("bad -dim value '") + a.current() + "'"};
        o.have_dim = true;
        for (int k = 0; k < 3; ++k) {
            const char axis = char('x' + k);
            if (!(o.dim[2 * k] < o.dim[2 * k + 1]) && (k < 2 || o.dim[4] > o.dim[5]))
                throw Usage{std::string("-dim: the box is ") + (o.dim[2 * k] > o.dim[2 * k + 1] ? "reversed" : "empty") +
                            " in " + axis + " (" + axis + "min " + fmt_word(o.dim[2 * k]) + ", " + axis + "max " +
                            fmt_word(o.dim[2 * k + 1]) + "): give -dim xmin xmax ymin ymax zmin zmax"};
        }
        break;
    case 's':
        if (plus || s != "-s") throw Usage{"unknown option " + s};
        o.pkg.field_specs.push_back(a.value(s, "field assignments"));
        break;
    case 'W':
        if (plus || s != "-W") throw Usage{"unknown option " + s};
        o.pkg.window6 = true;
        break;
    default:
        if (s.rfind("-recover", 0) == 0) throw Usage{"-recover is not supported; rerun with --checkpoint DIR instead"};
        throw Usage{"unknown option " + s};
    }
}

}  // namespace

Options parse(int argc, char** argv) {
    Options o;
    o.gen.threads = 0;  // all cores (genBSDF: 1 process)
    o.gen.trace.split = 16;  // see TraceConfig::split; --split 0 for plain analog photons
    o.gen.coverage = true;   // trees: every exit bin reached (GenerateConfig::coverage)
    o.gen.backward = true;
    o.gen.forward = false;
    Args a{argc, argv};
    for (; a.i < argc; ++a.i) {
        const char* w = argv[a.i];
        if (!((w[0] == '-' || w[0] == '+') && w[1] != '\0')) break;
        const std::string s = w;
        if (!long_option(s, a, o)) radiance_option(s, a, o);
    }
    for (; a.i < argc; ++a.i) {
        // genBSDF reads every word after the first input as an input; a word that
        // looks like one of our options there is almost always a misplaced option.
        const std::string w = argv[a.i];
        if (!o.inputs.empty() && w.size() > 1 && (w[0] == '-' || w[0] == '+') && !std::ifstream(w)) {
            Options probe;
            Args pa{argc, argv};
            pa.i = a.i;
            bool known = false;
            try {
                known = long_option(w, pa, probe);
                if (!known) radiance_option(w, pa, probe), known = true;
            } catch (const Usage& u) {
                known = u.why.rfind("unknown option", 0) != 0;
            }
            if (known)
                throw Usage{"option " + w + " comes after the input " + o.inputs.front() +
                            ": options must come before the inputs, as in genBSDF"};
        }
        o.inputs.push_back(w);
    }
    if (!o.gen.backward && !o.gen.forward) throw Usage{"Must have at least one of +forward or +backward"};
    try {
        (void)bsdf::tally_bytes(o.gen);  // the library's range check on -t3/-t4 N
    } catch (const bsdf::UsageError& e) {
        throw Usage{e.what()};
    }
    if (o.gen.basis == bsdf::BasisKind::tree3 && !(o.gen.backward && o.gen.forward))
        o.warnings.push_back("recommend both +forward and +backward with -t3");
    o.gen.chroma = o.colour;
    if (o.gen.max_photons > 0 && !(o.gen.target_error > 0))
        throw Usage{"--max-photons caps a --target-error run; without a target, -c sets the photons"};
    if (o.part_n > 0 && o.checkpoint.empty())
        throw Usage{"--part needs --checkpoint DIR: the folder where the parts are saved and then assembled"};
    if (o.gen.target_error > 0 && !o.checkpoint.empty())
        throw Usage{"--checkpoint cannot be combined with --target-error (its rounds are not saved)"};
    if (o.have_reduce && o.gen.basis == bsdf::BasisKind::klems)
        o.warnings.push_back("--reduce applies to tensor trees; a Klems matrix is not reduced");
    // A tree with a target error is reduced by its noise unless the command asks
    // for the percentile rule (--reduce percentile, or -t): the percentile rule
    // knows nothing of the variances the target run measured, and its fine trees
    // keep the noise (issue 11: -t4 7).
    if (o.gen.target_error > 0 && o.gen.basis != bsdf::BasisKind::klems && !o.have_reduce && !o.have_percentile)
        o.pkg.noise_reduce = true;
    if (o.pkg.noise_reduce && o.pkg.percentile < 0)
        throw Usage{"--reduce noise and -t with a negative percentile (no reduction) contradict each other"};
    bool ir = false, blocks = false;
    for (const BandOption& b : o.bands) (b.ir ? ir : blocks) = true;
    if (ir && !blocks) throw Usage{"--band IR needs a Solar, Visible or NIR band as well (the file holds their blocks)"};

    if (o.colour && !o.bands.empty()) {
        bool visible = false;
        for (const BandOption& b : o.bands) visible = visible || b.spectrum == bsdf::Spectrum::Visible;
        if (!visible) o.warnings.push_back("+C applies to the Visible band only, and there is none");
    }
    return o;
}

}  // namespace bsdf::job
