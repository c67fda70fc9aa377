// genbsdf: a BSDF from a geometric model of a complex fenestration system,
// command-line compatible with Radiance's genBSDF (spec/genbsdf.md §1).
//
// genBSDF's options are Radiance-style words recognised by their leading
// characters (+f/-forward, -t3 vs -t 3, -dim x0 x1 ...), so they are parsed by hand,
// left to right, until the first word that is not an option; the rest are inputs.
// Additions (long options): --periodic x|y|xy, --split K (photon splitting at
// diffusing surfaces, default 16; 0 = plain analog photons), --seed N, --klems
// full|half|quarter, --quiet, -o/--output FILE (output_file.h), --checkpoint
// DIR (resumable runs, libgen/generate/checkpoint.h), --target-error PCT,
// --max-photons N, --error-report FILE, --reduce percentile|noise, --help.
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
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "options.h"

#include <libgen/generate/bsdf_output.h>
#include <libgen/generate/checkpoint.h>
#include <libgen/generate/generator.h>
#include <libgen/scene/geometry_checks.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/scene_input.h>
#include <libreduce/core/output_file.h>
#include <libreduce/xml/bsdf_document.h>

namespace {

using namespace genbsdf;

bsdf::Scene load(const Options& o, const std::vector<std::string>& files) {
    bsdf::ReadOptions ro;
    ro.warn = [](const std::string& m) { std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str()); };
    ro.mgf_by_default = o.mgf_input;  // the extension decides for .mgf, .obj and meshes
    bsdf::Scene scene = bsdf::load_scene(std::vector<std::filesystem::path>(files.begin(), files.end()), ro);
    scene.set_specular_threshold(o.specular_threshold);
    return scene;
}

std::string format_duration(double s) {
    char buf[32];
    const long t = long(s + 0.5);
    if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
}

// A progress bar on stderr, redrawn a few times a second while the sampler runs;
// `label` says what a checkpoint resumed. Rates count only photons traced now. A
// --target-error run does not know its total in advance: each round sets the
// photons planned so far and the estimate against the target.
class Progress {
public:
    Progress(std::atomic<std::uint64_t>& done, std::uint64_t total, std::uint64_t resumed, std::string label)
        : done_(done), total_(total), start_(resumed), label_(std::move(label)) {
        thread_ = std::thread([this] { run(); });
    }
    ~Progress() {
        stop_ = true;
        thread_.join();
        std::fprintf(stderr, "\r%-79s\r", "");
    }
    // After a round: photons planned in all (traced and next round) and the status text.
    void round(std::uint64_t total, std::string status) {
        std::lock_guard<std::mutex> lock(mutex_);
        total_ = total;
        status_ = std::move(status);
    }

private:
    void run() {
        const auto t0 = std::chrono::steady_clock::now();
        while (!stop_) {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));
            std::uint64_t total;
            std::string status;
            {
                std::lock_guard<std::mutex> lock(mutex_);
                total = total_;
                status = status_;
            }
            const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            const std::uint64_t d = done_.load(std::memory_order_relaxed);
            const double frac = total ? std::min(1.0, double(d) / double(total)) : 1.0;
            const int w = 30, filled = int(frac * w);
            const double rate = dt > 0 && d > start_ ? double(d - start_) / dt : 0;
            const double eta = rate > 0 && double(total) > double(d) ? (double(total) - double(d)) / rate : 0;
            std::fprintf(stderr, "\rgenbsdf [%.*s%*s] %5.1f%%  %.2f Mphotons/s  ETA %s%s%s ", filled,
                         "##############################", w - filled, "", 100 * frac, rate * 1e-6,
                         format_duration(eta).c_str(), label_.c_str(), status.c_str());
            std::fflush(stderr);
        }
    }
    std::atomic<std::uint64_t>& done_;
    std::mutex mutex_;
    std::uint64_t total_, start_;
    std::string label_, status_;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

std::string block_name(const bsdf::BlockError& e) {
    const bool back = e.side == bsdf::RunSide::backward;
    return std::string(e.transmission ? "Transmission " : "Reflection ") + (back ? "Back" : "Front");
}

std::string percent(double f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g%%", 100 * f);
    return buf;
}

const char* basis_name(const bsdf::GenerateConfig& c) {
    switch (c.basis) {
    case bsdf::BasisKind::tree3: return "TensorTree3";
    case bsdf::BasisKind::tree4: return "TensorTree4";
    default: break;
    }
    return c.klems == bsdf::KlemsKind::Half ? "Klems half" : c.klems == bsdf::KlemsKind::Quarter ? "Klems quarter" : "Klems full";
}

// Why a tree block still stores zeros (BlockError::zero_leaves), after ": ".
const char* zero_reason(const bsdf::BlockError& e, bool diffuse) {
    if (!diffuse) return ": directions no path reaches (no Lambertian part scatters into them)";
    return e.transmission ? ": directions no photon reached (blocked by the geometry, or too few photons: raise -c)"
                          : ": regions no photon reached at all (too few photons: raise -c)";
}

void print_summary(const bsdf::GenerateResult& r, const std::vector<bsdf::BlockError>& errors, const Options& o,
                   double total_seconds) {
    const int threads = r.threads;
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
    const bool tree = r.basis.kind() != bsdf::BasisKind::klems;
    for (const bsdf::BlockError& e : errors) {
        std::fprintf(stderr, "genbsdf: estimated error, %-18s F_rms %.4f", block_name(e).c_str(), e.f_rms);
        if (tree)
            std::fprintf(stderr, " (tree leaves %.4f, tree error %.4f, tree F_rms %.4f)", e.leaf_f_rms, e.tree_error,
                         e.tree_f_rms());
        std::fprintf(stderr, "  dh_rms %.5f  worst dh %.5f\n", e.dh_rms, e.dh_worst);
    }
    // The Lambertian parts Radiance extracts from the trees, and the zeros left.
    for (const bsdf::BlockError& e : errors) {
        if (e.lambertian < 0) continue;
        std::fprintf(stderr, "genbsdf: %-18s Lambertian part %.1f %%, %llu zero value%s%s\n", block_name(e).c_str(),
                     100 * e.lambertian, static_cast<unsigned long long>(e.zero_leaves), e.zero_leaves == 1 ? "" : "s",
                     e.zero_leaves == 0 ? "" : zero_reason(e, r.diffuse));
    }
    if (r.target.target > 0) {
        const std::string t = percent(r.target.target), w = percent(r.target.worst);
        if (r.target.met)
            std::fprintf(stderr, "genbsdf: target error %s met in %d round%s (largest estimate %s)\n", t.c_str(),
                         r.target.rounds, r.target.rounds == 1 ? "" : "s", w.c_str());
        else
            std::fprintf(stderr, "genbsdf: target error %s NOT met: %s after %d rounds (largest estimate %s)\n",
                         t.c_str(), r.target.capped ? "--max-photons stopped the run" : "the round limit stopped the run",
                         r.target.rounds, w.c_str());
    }
}

// The estimates as one comment line of the XML (genbsdf.md §12 keeps the
// "Created by" line first).
std::string error_comment(const bsdf::GenerateResult& r, const std::vector<bsdf::BlockError>& errors,
                          const std::string& band) {
    std::string c = "Estimated errors" + (band.empty() ? std::string() : " (" + band + ")") + ", " +
                    std::to_string(r.photons) + " photons:";
    char buf[160];
    for (const bsdf::BlockError& e : errors) {
        std::snprintf(buf, sizeof buf, " %s F_rms %.4f", block_name(e).c_str(), e.f_rms);
        c += buf;
        if (r.basis.kind() != bsdf::BasisKind::klems) {
            std::snprintf(buf, sizeof buf, " leaves %.4f tree_error %.4f tree_F_rms %.4f", e.leaf_f_rms, e.tree_error,
                          e.tree_f_rms());
            c += buf;
        }
        std::snprintf(buf, sizeof buf, " dh_rms %.5f worst_dh %.5f;", e.dh_rms, e.dh_worst);
        c += buf;
    }
    if (r.target.target > 0) {
        std::snprintf(buf, sizeof buf, " target %s %s after %d rounds", percent(r.target.target).c_str(),
                      r.target.met ? "met" : "not met", r.target.rounds);
        c += buf;
    }
    return c;
}

std::string json_number(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

// --error-report: the estimates as JSON (one object; bands, when given, are named
// in every block and run).
std::string error_report(const std::vector<const bsdf::GenerateResult*>& results,
                         const std::vector<std::vector<bsdf::BlockError>>& errors,
                         const std::vector<std::string>& bands) {
    std::uint64_t photons = 0, rays = 0;
    double seconds = 0;
    bool met = true;
    int rounds = 0;
    double target = 0;
    for (const bsdf::GenerateResult* r : results) {
        photons += r->photons;
        rays += r->rays;
        seconds += r->seconds;
        met = met && r->target.met;
        rounds = std::max(rounds, r->target.rounds);
        target = r->target.target;
    }
    std::string j = "{\"photons\": " + std::to_string(photons) + ", \"rays\": " + std::to_string(rays) +
                    ", \"seconds\": " + json_number(seconds) + ", \"target_error\": " +
                    (target > 0 ? json_number(target) : "null") + ", \"target_met\": " +
                    (target > 0 ? (met ? "true" : "false") : "null") + ", \"rounds\": " + std::to_string(rounds) +
                    ",\n \"blocks\": [";
    bool first = true;
    for (std::size_t k = 0; k < results.size(); ++k)
        for (const bsdf::BlockError& e : errors[k]) {
            j += first ? "\n  " : ",\n  ";
            first = false;
            j += "{\"name\": \"" + block_name(e) + "\", ";
            if (!bands[k].empty()) j += "\"band\": \"" + bands[k] + "\", ";
            j += "\"F_rms\": " + json_number(e.f_rms) + ", \"dh_rms\": " + json_number(e.dh_rms) +
                 ", \"dh_worst\": " + json_number(e.dh_worst);
            if (results[k]->basis.kind() != bsdf::BasisKind::klems) {
                j += ", \"leaf_F_rms\": " + json_number(e.leaf_f_rms) + ", \"tree_error\": " + json_number(e.tree_error) +
                     ", \"tree_F_rms\": " + json_number(e.tree_f_rms()) + ", \"lambertian\": " +
                     json_number(e.lambertian) + ", \"zero_values\": " + std::to_string(e.zero_leaves);
                if (e.zero_leaves > 0)
                    j += std::string(", \"zeros_why\": \"") + (zero_reason(e, results[k]->diffuse) + 2) + "\"";
            }
            j += "}";
        }
    j += "],\n \"runs\": [";
    first = true;
    for (std::size_t k = 0; k < results.size(); ++k)
        for (const bsdf::RunTally& run : results[k]->runs) {
            j += first ? "\n  " : ",\n  ";
            first = false;
            j += "{\"side\": \"" + std::string(run.side == bsdf::RunSide::backward ? "backward" : "forward") + "\", ";
            if (!bands[k].empty()) j += "\"band\": \"" + bands[k] + "\", ";
            j += "\"cells\": [";
            for (int b = 0; b < run.n_in; ++b) {
                const bsdf::CellTally& c = run.cells[std::size_t(b)];
                j += (b ? ",\n   " : "\n   ");
                j += "{\"cell\": " + std::to_string(b) + ", \"photons\": " + std::to_string(c.photons) +
                     ", \"T\": " + json_number(c.account.transmitted) + ", \"T_sigma\": " +
                     json_number(c.transmitted_error) + ", \"R\": " + json_number(c.account.reflected) +
                     ", \"R_sigma\": " + json_number(c.reflected_error) + "}";
            }
            j += "]}";
        }
    j += "]}\n";
    return j;
}

// The original arguments joined by single spaces (genbsdf.md §12 item 7), less
// "-n N", "--quiet", "-o FILE", "--checkpoint DIR" and "--error-report FILE": the thread count, the
// verbosity, where the file goes and whether the run was resumable are not
// properties of the data, and leaving them out keeps the file byte-identical
// whatever the thread count and however often the run was resumed. It is also
// the command a checkpoint must match. (The XML writer splits the "--" of long
// options, which a comment cannot hold.)
std::string join_args(int argc, char** argv) {
    std::string s;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if ((a == "-n" || a == "-o" || a == "--output" || a == "--checkpoint" || a == "--error-report") && i + 1 < argc) {
            ++i;
            continue;
        }
        if (a == "--quiet") continue;
        if (!s.empty()) s += ' ';
        s += a;
    }
    return s;
}

// One traced band: its scene (the band's file, then the common inputs) and result.
// Without --band there is one, Visible.
struct BandRun {
    std::string name = "Visible";
    bsdf::Spectrum spectrum = bsdf::Spectrum::Visible;
    bool ir = false;
    std::string file;  // the band's own file (empty without --band)
    bsdf::Scene scene;
    bsdf::GenerateResult result;
    // The Y trees of the last error estimate (trees only), written as they are.
    std::vector<bsdf::TensorTree> y_trees;
};

// Traces one band, resuming from (and saving to) `checkpoint_dir` when given.
bsdf::GenerateResult trace_band(BandRun& band, bsdf::GenerateConfig gen, const Options& o,
                                const std::string& checkpoint_dir, const std::string& command,
                                const std::string& mgf) {
    std::unique_ptr<bsdf::Checkpoint> checkpoint;
    std::string resumed;
    const std::string label = o.bands.empty() ? "" : " band " + band.name;
    if (!checkpoint_dir.empty()) {
        // The same command on the same scene (and embedded geometry) resumes;
        // anything else is refused before tracing.
        bsdf::CheckpointKey key;
        key.command = command;
        key.geometry = bsdf::fnv1a(mgf.data(), mgf.size(), bsdf::scene_fingerprint(band.scene));
        checkpoint = std::make_unique<bsdf::Checkpoint>(checkpoint_dir, key, gen);
        gen.store = checkpoint.get();
        if (checkpoint->resumed() > 0) {
            resumed = "  (" + std::to_string(checkpoint->resumed()) + " of " +
                      std::to_string(checkpoint->total_cells()) + " cells resumed)";
            if (!o.quiet)
                std::fprintf(stderr, "genbsdf: resuming from checkpoint %s: %zu of %zu incident cells done\n",
                             checkpoint_dir.c_str(), checkpoint->resumed(), checkpoint->total_cells());
        }
    }
    std::atomic<std::uint64_t> done{0};
    gen.progress = &done;
    const bool show = !o.quiet && isatty(2);
    const bsdf::IncidentBasis basis = bsdf::make_basis(gen);
    std::uint64_t nx, ny;
    bsdf::aperture_strata(gen.samples, gen.box.hi.x - gen.box.lo.x, gen.box.hi.y - gen.box.lo.y, nx, ny);
    const std::uint64_t total = std::uint64_t(basis.incident_count()) * nx * ny * (int(gen.backward) + int(gen.forward));
    std::unique_ptr<Progress> bar;
    const std::uint64_t resumed_photons = checkpoint ? checkpoint->resumed() * nx * ny : 0;
    if (show) bar = std::make_unique<Progress>(done, total, resumed_photons, label + resumed);
    if (gen.target_error > 0) {
        // The target applies to the blocks written, trees at their leaves.
        gen.block_errors = [&o, &band](const bsdf::GenerateResult& r) {
            return bsdf::block_errors(r, o.pkg, &band.y_trees);
        };
        gen.on_round = [&](const bsdf::GenerateConfig::RoundReport& rr) {
            if (!bar) return;
            bar->round(rr.photons + rr.next_photons, "  round " + std::to_string(rr.round + 1) + ": error " +
                                                         percent(rr.worst) + " (target " +
                                                         percent(gen.target_error) + ")");
        };
    }
    return bsdf::generate(band.scene, gen);
}

// --band IR (WINDOW's thermal-IR properties of the layer): the hemispherical
// transmittance TIR (the mean of the two sides', equal by reciprocity) and each
// side's emissivity 1 - T - R, hemispherically averaged, with their standard errors.
struct ThermalIr {
    double tir = 0, tir_error = 0, front = 0, front_error = 0, back = 0, back_error = 0;
};
ThermalIr thermal_ir(const bsdf::GenerateResult& r) {
    const bsdf::RunSummary f = r.summary(*r.run(bsdf::RunSide::forward));
    const bsdf::RunSummary b = r.summary(*r.run(bsdf::RunSide::backward));
    ThermalIr ir;
    ir.tir = (f.hemi_t + b.hemi_t) / 2;
    ir.tir_error = std::sqrt(f.hemi_t_error * f.hemi_t_error + b.hemi_t_error * b.hemi_t_error) / 2;
    // WINDOW's front is the outside: light from -Z, our forward run.
    ir.front = 1 - f.hemi_t - f.hemi_r;
    ir.front_error = std::hypot(f.hemi_t_error, f.hemi_r_error);
    ir.back = 1 - b.hemi_t - b.hemi_r;
    ir.back_error = std::hypot(b.hemi_t_error, b.hemi_r_error);
    return ir;
}

std::string fixed6(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", v);
    return buf;
}

}  // namespace

int main(int argc, char** argv) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
        Options o = parse(argc, argv);
        for (const std::string& w : o.warnings) std::fprintf(stderr, "genbsdf: warning: %s\n", w.c_str());
        // An output that cannot be written is refused before hours of tracing.
        if (!o.output.empty()) bsdf::check_output_path(o.output);
        if (!o.error_report.empty()) bsdf::check_output_path(o.error_report);

        // Every band's scene is read and compared before anything is traced.
        std::vector<BandRun> bands;
        if (o.bands.empty()) {
            if (o.inputs.empty()) throw bsdf::InputError("no geometry: give at least one input file");
            bands.emplace_back();
            bands.back().scene = load(o, o.inputs);
        } else {
            for (const BandOption& b : o.bands) {
                BandRun run;
                run.name = b.name;
                run.spectrum = b.spectrum;
                run.ir = b.ir;
                run.file = b.file;
                std::vector<std::string> files{b.file};
                files.insert(files.end(), o.inputs.begin(), o.inputs.end());
                run.scene = load(o, files);
                bands.push_back(std::move(run));
            }
        }
        for (const BandRun& b : bands)
            if (b.scene.triangle_count() == 0)
                throw bsdf::InputError("no geometry: the input" + (b.file.empty() ? "" : " of band " + b.name) +
                                       " holds no surfaces");
        for (std::size_t k = 1; k < bands.size(); ++k) {
            const std::string diff = bsdf::first_geometry_difference(bands[0].scene, bands[k].scene);
            if (!diff.empty())
                throw bsdf::InputError("band " + bands[k].name + " (" + bands[k].file + "): its geometry is not band " +
                                       bands[0].name + "'s (" + bands[0].file + "): " + diff);
        }
        // The geometry (and, embedded, the materials) of the Visible band, else the
        // first band that has blocks.
        const BandRun* main_band = &bands.front();
        for (const BandRun& b : bands)
            if (!b.ir && (main_band->ir || b.spectrum == bsdf::Spectrum::Visible)) main_band = &b;
        const bsdf::Scene& scene = main_band->scene;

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
        const std::string command = join_args(argc, argv);  // also what a checkpoint must match
        o.pkg.comments.push_back("Created by: genBSDF " + command);
        if (o.pkg.embed_geometry) {
            // §13: re-centred on the Z axis.
            char head[128];
            std::snprintf(head, sizeof head, "xf -t %.6f %.6f 0\n", -(box.lo.x + box.hi.x) / 2,
                          -(box.lo.y + box.hi.y) / 2);
            o.pkg.mgf = std::string(head) + bsdf::mgf_string(scene) + "xf\n";
        }

        for (BandRun& b : bands) {
            bsdf::GenerateConfig gen = o.gen;
            if (b.ir) {  // both emissivities; no colour in the thermal IR
                gen.forward = gen.backward = true;
                gen.chroma = false;
            }
            const std::string dir =
                o.checkpoint.empty() || o.bands.empty() ? o.checkpoint : o.checkpoint + "/band-" + b.name;
            b.result = trace_band(b, gen, o, dir, command, o.pkg.mgf);
            // Coloured materials are weighted by their CIE Y, which is the
            // photopic (Visible) weighting; other bands' files should be grey.
            if (!o.bands.empty() && b.spectrum != bsdf::Spectrum::Visible && b.result.rgb_transport)
                std::fprintf(stderr,
                             "genbsdf: warning: band %s (%s) has coloured materials: its values are their "
                             "luminance (CIE Y) averages\n",
                             b.name.c_str(), b.file.c_str());
        }

        // Error estimates: the last round's for a target run, else computed now.
        std::vector<std::vector<bsdf::BlockError>> errors;
        for (BandRun& b : bands) {
            errors.push_back(b.result.errors.empty() || b.ir ? bsdf::block_errors(b.result, o.pkg, &b.y_trees)
                                                             : b.result.errors);
            if (!b.ir) o.pkg.comments.push_back(error_comment(b.result, errors.back(), o.bands.empty() ? "" : b.name));
            if (b.result.target.target > 0 && !b.result.target.met) {
                std::string which;
                for (const bsdf::BlockError& e : errors.back())
                    which += (which.empty() ? "" : ", ") + block_name(e) + " " + percent(e.leaf_f_rms) +
                             (e.leaf_f_rms <= b.result.target.target ? " (met)" : " (not met)");
                std::fprintf(stderr, "genbsdf: warning: %s%s before the target error %s: %s; the file holds what was reached\n",
                             o.bands.empty() ? "" : ("band " + b.name + ": ").c_str(),
                             b.result.target.capped ? ("--max-photons " + std::to_string(o.gen.max_photons) + " stopped the run").c_str()
                                                    : ("the run stopped after " + std::to_string(b.result.target.rounds) + " rounds").c_str(),
                             percent(b.result.target.target).c_str(), which.c_str());
            }
        }

        std::vector<std::string> w;
        if (o.bands.empty()) {
            w = bsdf::write_bsdf_xml(bands.front().result, o.pkg, o.output, &bands.front().y_trees);
        } else {
            std::vector<bsdf::BandResult> out;
            for (const BandRun& b : bands) {
                if (!b.ir) {
                    out.push_back({b.spectrum, &b.result, &b.y_trees});
                    continue;
                }
                const ThermalIr ir = thermal_ir(b.result);
                o.pkg.extra_fields.emplace_back("c", o.conductivity_text);
                o.pkg.extra_fields.emplace_back("ef", fixed6(ir.front));
                o.pkg.extra_fields.emplace_back("eb", fixed6(ir.back));
                o.pkg.extra_fields.emplace_back("tir", fixed6(ir.tir));
                if (!o.quiet)
                    std::fprintf(stderr,
                                 "genbsdf: band IR: TIR %.6f +- %.2g, EmissivityFront %.6f +- %.2g, "
                                 "EmissivityBack %.6f +- %.2g (1 - T - R, hemispherical)\n",
                                 ir.tir, ir.tir_error, ir.front, ir.front_error, ir.back, ir.back_error);
            }
            w = bsdf::write_bsdf_xml(out, o.pkg, o.output);
        }
        for (const std::string& m : w) std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str());
        if (!o.error_report.empty()) {
            std::vector<const bsdf::GenerateResult*> rs;
            std::vector<std::string> names;
            for (const BandRun& b : bands) {
                rs.push_back(&b.result);
                names.push_back(o.bands.empty() ? "" : b.name);
            }
            bsdf::write_output_file(o.error_report, error_report(rs, errors, names));
        }
        if (!o.checkpoint.empty()) std::filesystem::remove_all(o.checkpoint);  // the output is complete
        if (!o.quiet)
            for (std::size_t k = 0; k < bands.size(); ++k) {
                const BandRun& b = bands[k];
                if (!o.bands.empty()) std::fprintf(stderr, "genbsdf: band %s (%s)\n", b.name.c_str(), b.file.c_str());
                print_summary(b.result, errors[k], o,
                              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
        return 0;
    } catch (const Usage& u) {
        if (u.why.empty()) {  // --help, on stdout
            std::printf("%s\n%s", kUsage, kHelp);
            return 0;
        }
        std::fprintf(stderr, "genbsdf: error: %s\n", u.why.c_str());
        std::fprintf(stderr, "%s\n", kUsage);
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "genbsdf: error: %s\n", e.what());
        return 1;
    }
}
