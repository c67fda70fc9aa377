// genbsdf: a BSDF from a geometric model of a complex fenestration system,
// command-line compatible with Radiance's genBSDF (spec/genbsdf.md §1).
//
// genBSDF's options are Radiance-style words recognised by their leading
// characters (+f/-forward, -t3 vs -t 3, -dim x0 x1 ...), so they are parsed by hand,
// left to right, until the first word that is not an option; the rest are inputs.
// Additions (long options): --periodic x|y|xy, --split K (photon splitting at the
// first diffusing surface, default 16; 0 = plain analog photons), --seed N, --klems full|half|quarter, --quiet,
// -o/--output FILE (written atomically), --help.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <libgen/generate/bsdf_output.h>
#include <libgen/generate/generator.h>
#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/scene_input.h>
#include <libreduce/xml/bsdf_document.h>

namespace {

const char* kUsage =
    "Usage: genbsdf [-n Nproc][-c Nsamp][-W][-t{3|4} Nlog2][-t pctcull][-r \"ropts\"]\n"
    "               [-s \"x=string;y=string\"][-dim xmin xmax ymin ymax zmin zmax]\n"
    "               [{+|-}C][{+|-}a][{+|-}f[orward]][{+|-}b[ackward]][{+|-}mgf][{+|-}geom unit]\n"
    "               [--periodic x|y|xy][--split K][--seed N][--klems full|half|quarter][--quiet][-o file]\n"
    "               input ..";

struct Usage {
    std::string why;
};

struct Options {
    bsdf::GenerateConfig gen;
    bsdf::PackageConfig pkg;
    bool colour = false;
    bool mgf_input = false;
    bool have_dim = false;
    double dim[6] = {0, 0, 0, 0, 0, 0};
    bool quiet = false;
    std::string output;
    std::vector<std::string> inputs;
    std::vector<std::string> warnings;
};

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

// -r "ropts": the tracing options we support, rcontrib's names (genbsdf.md §7).
void parse_ropts(const std::string& text, Options& o) {
    std::istringstream in(text);
    std::vector<std::string> w;
    for (std::string t; in >> t;) w.push_back(t);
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
        } else {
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

Options parse(int argc, char** argv) {
    Options o;
    o.gen.threads = 0;  // all cores (genBSDF: 1 process)
    o.gen.trace.split = 16;  // see TraceConfig::split; --split 0 for plain analog photons
    o.gen.backward = true;
    o.gen.forward = false;
    int i = 1;
    auto value = [&](const std::string& opt, const char* what) -> const char* {
        if (i + 1 >= argc) throw Usage{"option " + opt + " needs " + what};
        return argv[++i];
    };
    for (; i < argc; ++i) {
        const char* a = argv[i];
        if (!((a[0] == '-' || a[0] == '+') && a[1] != '\0')) break;
        const std::string s = a;
        const bool plus = a[0] == '+';
        if (s == "--help") throw Usage{""};
        if (s == "--quiet") { o.quiet = true; continue; }
        if (s == "-o" || s == "--output") { o.output = value(s, "a file name"); continue; }
        if (s == "--seed") {
            long long v;
            if (!parse_long(value(s, "a number"), v) || v < 0) throw Usage{std::string("bad seed '") + argv[i] + "'"};
            o.gen.seed = std::uint64_t(v);
            continue;
        }
        if (s == "--split") {
            long long v;
            if (!parse_long(value(s, "a count"), v) || v < 0 || v > 100000)
                throw Usage{std::string("bad split count '") + argv[i] + "'"};
            o.gen.trace.split = int(v);
            continue;
        }
        if (s == "--periodic") {
            const std::string p = value(s, "x, y or xy");
            if (p == "x") o.gen.trace.periodic = bsdf::periodic_x;
            else if (p == "y") o.gen.trace.periodic = bsdf::periodic_y;
            else if (p == "xy" || p == "yx") o.gen.trace.periodic = bsdf::periodic_xy;
            else throw Usage{"--periodic takes x, y or xy, not '" + p + "'"};
            continue;
        }
        if (s == "--klems") {
            const std::string k = value(s, "full, half or quarter");
            if (k == "full") o.gen.klems = bsdf::KlemsKind::Full;
            else if (k == "half") o.gen.klems = bsdf::KlemsKind::Half;
            else if (k == "quarter") o.gen.klems = bsdf::KlemsKind::Quarter;
            else throw Usage{"--klems takes full, half or quarter, not '" + k + "'"};
            continue;
        }
        if (s.rfind("--", 0) == 0) throw Usage{"unknown option " + s};
        switch (a[1]) {
        case 'c': {
            if (plus || s != "-c") throw Usage{"unknown option " + s};
            long long v;
            if (!parse_long(value(s, "a sample count"), v) || v < 1)
                throw Usage{std::string("bad sample count '") + argv[i] + "'"};
            o.gen.samples = std::uint64_t(v);
            break;
        }
        case 'n': {
            if (plus || s != "-n") throw Usage{"unknown option " + s};
            long long v;
            if (!parse_long(value(s, "a process count"), v) || v < 1)
                throw Usage{std::string("bad process count '") + argv[i] + "'"};
            o.gen.threads = int(std::min<long long>(v, 4096));
            break;
        }
        case 'r':
            if (plus || s != "-r") throw Usage{"unknown option " + s};
            parse_ropts(value(s, "ray-tracing options"), o);
            break;
        case 't':
            if (plus) throw Usage{"unknown option " + s};
            if (s == "-t3" || s == "-t4") {
                o.gen.basis = s == "-t3" ? bsdf::BasisKind::tree3 : bsdf::BasisKind::tree4;
                o.gen.log2_res = 4;
                if (i + 1 < argc && is_integer_word(argv[i + 1])) o.gen.log2_res = std::atoi(argv[++i]);
            } else if (s == "-t") {
                double p;
                if (!parse_double(value(s, "a percentile"), p)) throw Usage{std::string("bad percentile '") + argv[i] + "'"};
                if (p >= 100) throw Usage{"culling percentile must be less than 100"};
                o.pkg.percentile = p;
            } else {
                throw Usage{"unknown option " + s};
            }
            break;
        case 'C':
            o.colour = plus;
            break;
        case 'a':
            o.pkg.reciprocity_average = plus;
            break;
        case 'f':
            o.gen.forward = plus;
            break;
        case 'b':
            o.gen.backward = plus;
            break;
        case 'm':
            o.mgf_input = plus;
            break;
        case 'g': {
            try {
                o.pkg.unit = bsdf::canonical_unit(value(s, "a unit"));
            } catch (const bsdf::UsageError& e) {
                throw Usage{e.what()};
            }
            o.pkg.embed_geometry = plus;
            break;
        }
        case 'd': {
            if (plus) throw Usage{"unknown option " + s};
            for (int k = 0; k < 6; ++k)
                if (!parse_double(value(s, "six numbers"), o.dim[k]))
                    throw Usage{std::string("bad -dim value '") + argv[i] + "'"};
            o.have_dim = true;
            break;
        }
        case 's':
            if (plus || s != "-s") throw Usage{"unknown option " + s};
            o.pkg.field_specs.push_back(value(s, "field assignments"));
            break;
        case 'W':
            if (plus || s != "-W") throw Usage{"unknown option " + s};
            o.pkg.window6 = true;
            break;
        default:
            if (s.rfind("-recover", 0) == 0) throw Usage{"-recover is not supported (no checkpoints are kept)"};
            throw Usage{"unknown option " + s};
        }
    }
    for (; i < argc; ++i) o.inputs.push_back(argv[i]);
    if (!o.gen.backward && !o.gen.forward) throw Usage{"Must have at least one of +forward or +backward"};
    try {
        (void)bsdf::tally_bytes(o.gen);  // the library's range check on -t3/-t4 N
    } catch (const bsdf::UsageError& e) {
        throw Usage{e.what()};
    }
    if (o.gen.basis == bsdf::BasisKind::tree3 && !(o.gen.backward && o.gen.forward))
        o.warnings.push_back("recommend both +forward and +backward with -t3");
    o.gen.chroma = o.colour;
    return o;
}

bsdf::Scene load(const Options& o) {
    bsdf::ReadOptions ro;
    ro.warn = [](const std::string& m) { std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str()); };
    ro.mgf_by_default = o.mgf_input;  // the extension decides for .mgf, .obj and meshes
    return bsdf::load_scene(std::vector<std::filesystem::path>(o.inputs.begin(), o.inputs.end()), ro);
}

std::string format_duration(double s) {
    char buf[32];
    const long t = long(s + 0.5);
    if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
}

// A progress bar on stderr, redrawn a few times a second while the sampler runs.
class Progress {
public:
    Progress(std::atomic<std::uint64_t>& done, std::uint64_t total) : done_(done), total_(total) {
        thread_ = std::thread([this] { run(); });
    }
    ~Progress() {
        stop_ = true;
        thread_.join();
        std::fprintf(stderr, "\r%-79s\r", "");
    }

private:
    void run() {
        const auto t0 = std::chrono::steady_clock::now();
        while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const std::uint64_t d = done_.load(std::memory_order_relaxed);
            const double frac = total_ ? double(d) / double(total_) : 1.0;
            const int w = 30, filled = int(frac * w);
            const double rate = dt > 0 ? d / dt : 0;
            const double eta = rate > 0 ? (double(total_) - double(d)) / rate : 0;
            std::fprintf(stderr, "\rgenbsdf [%.*s%*s] %5.1f%%  %.2f Mphotons/s  ETA %s ", filled,
                         "##############################", w - filled, "", 100 * frac, rate * 1e-6,
                         format_duration(eta).c_str());
            std::fflush(stderr);
        }
    }
    std::atomic<std::uint64_t>& done_;
    std::uint64_t total_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

const char* basis_name(const bsdf::GenerateConfig& c) {
    switch (c.basis) {
    case bsdf::BasisKind::tree3: return "TensorTree3";
    case bsdf::BasisKind::tree4: return "TensorTree4";
    default: break;
    }
    return c.klems == bsdf::KlemsKind::Half ? "Klems half" : c.klems == bsdf::KlemsKind::Quarter ? "Klems quarter" : "Klems full";
}

void print_summary(const bsdf::GenerateResult& r, const Options& o, double total_seconds) {
    const int threads = o.gen.threads > 0 ? o.gen.threads : int(std::thread::hardware_concurrency());
    std::fprintf(stderr, "genbsdf: %s, %d incident cells x %llu photons (%llu x %llu aperture strata)\n",
                 basis_name(o.gen), r.basis.incident_count(), (unsigned long long)r.photons_per_cell,
                 (unsigned long long)r.nx, (unsigned long long)r.ny);
    std::fprintf(stderr, "genbsdf: %llu photons in %.2f s tracing (%.2f s in all): %.3g photons/s, %.3g per thread (%d)\n",
                 (unsigned long long)r.photons, r.seconds, total_seconds, r.photons / std::max(r.seconds, 1e-9),
                 r.photons / std::max(r.seconds, 1e-9) / threads, threads);
    std::fprintf(stderr, "genbsdf: %.2f ray queries per photon, %.3g rays/s\n",
                 double(r.rays) / double(std::max<std::uint64_t>(r.photons, 1)), r.rays / std::max(r.seconds, 1e-9));
    for (const bsdf::RunTally& run : r.runs) {
        const bsdf::RunSummary s = r.summary(run);
        std::fprintf(stderr,
                     "genbsdf: %-8s (light from %s): normal T %.4f R %.4f | hemispherical T %.4f +- %.4f  R %.4f +- %.4f\n",
                     run.side == bsdf::RunSide::backward ? "backward" : "forward",
                     run.side == bsdf::RunSide::backward ? "+Z, room" : "-Z, outside", s.normal_t, s.normal_r,
                     s.hemi_t, s.hemi_t_error, s.hemi_r, s.hemi_r_error);
        std::fprintf(stderr, "genbsdf:          worst cell account: T %.4f R %.4f absorbed %.4f lost %.4f (sum %.6f)\n",
                     s.worst.transmitted, s.worst.reflected, s.worst.absorbed, s.worst.lost, s.worst.sum());
    }
}

// The original arguments joined by single spaces (genbsdf.md §12 item 7), less
// "-n N" and "-o FILE": the thread count and where the file goes are not
// properties of the data, and leaving them out keeps the file byte-identical
// whatever the thread count. (The XML writer splits the "--" of long options,
// which a comment cannot hold.)
std::string join_args(int argc, char** argv) {
    std::string s;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if ((a == "-n" || a == "-o") && i + 1 < argc) {
            ++i;
            continue;
        }
        if (!s.empty()) s += ' ';
        s += a;
    }
    return s;
}

}  // namespace

int main(int argc, char** argv) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
        Options o = parse(argc, argv);
        for (const std::string& w : o.warnings) std::fprintf(stderr, "genbsdf: warning: %s\n", w.c_str());
        if (o.inputs.empty()) throw bsdf::InputError("no geometry: give at least one input file");
        const bsdf::Scene scene = load(o);
        if (scene.triangle_count() == 0) throw bsdf::InputError("no geometry: the input holds no surfaces");

        bsdf::Bounds box = scene.bounds();
        if (o.have_dim) {
            box.lo = {o.dim[0], o.dim[2], o.dim[4]};
            box.hi = {o.dim[1], o.dim[3], o.dim[5]};
        }
        const bsdf::DeviceCheck dc = bsdf::check_device(box);
        for (const std::string& w : dc.warnings) std::fprintf(stderr, "genbsdf: warning: %s\n", w.c_str());
        o.gen.box = box;

        o.pkg.thickness = dc.thickness();
        o.pkg.width = dc.width();
        o.pkg.height = dc.height();
        o.pkg.threads = o.gen.threads;
        o.pkg.comments.push_back("Created by: genBSDF " + join_args(argc, argv));
        if (o.pkg.embed_geometry) {
            // §13: re-centred on the Z axis.
            char head[128];
            std::snprintf(head, sizeof head, "xf -t %.6f %.6f 0\n", -(box.lo.x + box.hi.x) / 2,
                          -(box.lo.y + box.hi.y) / 2);
            o.pkg.mgf = std::string(head) + bsdf::mgf_string(scene) + "xf\n";
        }

        std::atomic<std::uint64_t> done{0};
        o.gen.progress = &done;
        bsdf::GenerateResult result;
        {
            const bool show = !o.quiet && isatty(2);
            const bsdf::IncidentBasis basis = bsdf::make_basis(o.gen);
            std::uint64_t nx, ny;
            bsdf::aperture_strata(o.gen.samples, box.hi.x - box.lo.x, box.hi.y - box.lo.y, nx, ny);
            const std::uint64_t total =
                std::uint64_t(basis.incident_count()) * nx * ny * (int(o.gen.backward) + int(o.gen.forward));
            std::unique_ptr<Progress> bar;
            if (show) bar = std::make_unique<Progress>(done, total);
            result = bsdf::generate(scene, o.gen);
        }
        const std::vector<std::string> w = bsdf::write_bsdf_xml(result, o.pkg, o.output);
        for (const std::string& m : w) std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str());
        if (!o.quiet)
            print_summary(result, o,
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        return 0;
    } catch (const Usage& u) {
        if (!u.why.empty()) std::fprintf(stderr, "genbsdf: error: %s\n", u.why.c_str());
        std::fprintf(stderr, "%s\n", kUsage);
        return u.why.empty() ? 0 : 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "genbsdf: error: %s\n", e.what());
        return 1;
    }
}
