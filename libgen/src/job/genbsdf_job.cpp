#include <libgen/job/genbsdf_job.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <unistd.h>

#include <libgen/generate/checkpoint.h>
#include <libgen/generate/error_estimate.h>
#include <libgen/generate/ranks.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/scene_input.h>
#include <libgen/scene/geometry_checks.h>
#include <libgen/trace/embree_scene.h>
#include <libgen/trace/openness.h>
#include <libreduce/core/error.h>
#include <libreduce/core/output_file.h>
#include <libreduce/xml/xml_writer.h>

namespace bsdf::job {

namespace {

// The value the -s specs ("a=b;c=d", in order, wrapBSDF's -f rules) give a
// Material field, by nickname or full name (the last one wins), or "".
std::string given_field(const std::vector<std::string>& specs, const char* nick) {
    const std::string_view want = material_field_name(nick);
    std::string value;
    for (const std::string& spec : specs)
        for (const auto& [name, v] : parse_field_assignments(spec))
            if (const char* full = material_field_name(name); full && want == full) value = v;
    return value;
}

Scene load(const Options& o, const std::vector<std::string>& files, const JobHooks& hooks,
           Spectrum spectrum = Spectrum::Visible, const std::string& band = "Visible") {
    ReadOptions ro;
    ro.spectrum = spectrum;
    ro.band = band;
    ro.warn = [&hooks](const std::string& m) {
        if (hooks.warn) hooks.warn(m);
    };
    ro.mgf_by_default = o.mgf_input;  // the extension decides for .mgf, .obj and meshes
    Scene scene = load_scene(std::vector<std::filesystem::path>(files.begin(), files.end()), ro);
    scene.set_specular_threshold(o.specular_threshold);
    return scene;
}

// The estimates as one comment line of the XML (genbsdf.md §12 keeps the
// "Created by" line first).
std::string error_comment(const GenerateResult& r, const std::vector<BlockError>& errors,
                          const std::string& band) {
    std::string c = "Estimated errors" + (band.empty() ? std::string() : " (" + band + ")") + ", " +
                    std::to_string(r.photons) + " photons:";
    char buf[160];
    for (const BlockError& e : errors) {
        std::snprintf(buf, sizeof buf, " %s F_rms %.4f", block_name(e).c_str(), e.f_rms);
        c += buf;
        if (r.basis.kind() != BasisKind::klems) {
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
std::string report_json(const std::vector<const GenerateResult*>& results,
                        const std::vector<std::vector<BlockError>>& errors, const std::vector<std::string>& bands) {
    std::uint64_t photons = 0, rays = 0;
    double seconds = 0;
    bool met = true;
    int rounds = 0;
    double target = 0;
    for (const GenerateResult* r : results) {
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
        for (const BlockError& e : errors[k]) {
            j += first ? "\n  " : ",\n  ";
            first = false;
            j += "{\"name\": \"" + block_name(e) + "\", ";
            if (!bands[k].empty()) j += "\"band\": \"" + bands[k] + "\", ";
            j += "\"F_rms\": " + json_number(e.f_rms) + ", \"dh_rms\": " + json_number(e.dh_rms) +
                 ", \"dh_worst\": " + json_number(e.dh_worst);
            if (results[k]->basis.kind() != BasisKind::klems) {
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
        for (const RunTally& run : results[k]->runs) {
            j += first ? "\n  " : ",\n  ";
            first = false;
            j += "{\"side\": \"" + std::string(run.side == RunSide::backward ? "backward" : "forward") + "\", ";
            if (!bands[k].empty()) j += "\"band\": \"" + bands[k] + "\", ";
            j += "\"cells\": [";
            for (int b = 0; b < run.n_in; ++b) {
                const CellTally& c = run.cells[std::size_t(b)];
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

// The cells of --part K/N: every N-th, from K - 1 (round-robin, so that each part
// gets cells of every incidence).
std::vector<int> part_cells(int n_in, int k, int n) {
    std::vector<int> v;
    for (int b = k - 1; b < n_in; b += n) v.push_back(b);
    return v;
}

// The folder of part k of n inside a checkpoint folder.
std::filesystem::path part_dir(const std::string& dir, int k, int n) {
    return std::filesystem::path(dir) / ("part-" + std::to_string(k) + "-of-" + std::to_string(n));
}

// The parts a checkpoint folder holds (`part-K-of-N` subfolders): N, or 0 for none;
// folders of another N are refused.
int parts_in(const std::string& dir) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return 0;
    int n = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        int k = 0, m = 0;
        char tail = 0;
        if (std::sscanf(name.c_str(), "part-%d-of-%d%c", &k, &m, &tail) != 2 || !e.is_directory()) continue;
        if (n != 0 && m != n)
            throw InputError("checkpoint " + dir + ": holds parts of " + std::to_string(n) + " and of " +
                             std::to_string(m) + " (one --part K/N split per folder)");
        n = m;
    }
    return n;
}

// The N parts of a --part run, read together to assemble the file: a cell is
// restored from the part that holds it; every cell must be there.
class PartStore final : public CellStore {
public:
    explicit PartStore(std::vector<std::unique_ptr<Checkpoint>> parts) : parts_(std::move(parts)) {}
    bool restore(RunSide side, int cell, RunTally& run, std::uint64_t& rays) override {
        for (auto& p : parts_)
            if (p->restore(side, cell, run, rays)) return true;
        return false;
    }
    void save(RunSide, int, const RunTally&, std::uint64_t) override {}  // never reached: all cells restore
private:
    std::vector<std::unique_ptr<Checkpoint>> parts_;
};

// Traces one band, resuming from (and saving to) `checkpoint_dir` when given.
GenerateResult trace_band(BandRun& band, GenerateConfig gen, const Options& o, const std::string& checkpoint_dir,
                          const std::string& command, const std::string& mgf, const JobHooks& hooks) {
    std::unique_ptr<Checkpoint> checkpoint;
    std::unique_ptr<PartStore> parts;
    std::string resumed;
    const std::string label = o.bands.empty() ? "" : " band " + band.name;
    // Over ranks, checkpoints, progress and estimates are rank 0's; the other
    // ranks only trace what it sends (generator.h).
    if (gen.ranks && gen.ranks->rank() != 0) {
        gen.block_errors = nullptr;
        gen.on_round = nullptr;
        return generate(band.scene, gen);
    }
    const int n_parts = checkpoint_dir.empty() || o.part_n > 0 ? 0 : parts_in(checkpoint_dir);
    if (n_parts > 0) {
        // Assembling --part runs: every part must be there, made by this command
        // from this scene (each is a checkpoint of its own, checked as one).
        CheckpointKey key;
        key.command = command;
        key.geometry = fnv1a(mgf.data(), mgf.size(), scene_fingerprint(band.scene));
        std::vector<std::unique_ptr<Checkpoint>> list;
        std::string missing;
        for (int k = 1; k <= n_parts; ++k) {
            const std::filesystem::path d = part_dir(checkpoint_dir, k, n_parts);
            std::error_code ec;
            if (!std::filesystem::is_directory(d, ec)) {
                missing += (missing.empty() ? "" : ", ") + std::to_string(k);
                continue;
            }
            list.push_back(std::make_unique<Checkpoint>(d, key, gen));
            const std::size_t want = part_cells(make_basis(gen).incident_count(), k, n_parts).size() *
                                     std::size_t(int(gen.backward) + int(gen.forward));
            if (list.back()->resumed() < want)
                missing += (missing.empty() ? "" : ", ") + std::to_string(k) + " (" +
                           std::to_string(list.back()->resumed()) + " of its " + std::to_string(want) + " cells)";
        }
        if (!missing.empty())
            throw InputError("checkpoint " + checkpoint_dir + ": part" + (missing.find(',') == std::string::npos ? " " : "s ") +
                             missing + " of " + std::to_string(n_parts) +
                             " not done: run the command with --part K/" + std::to_string(n_parts) + " for each first");
        parts = std::make_unique<PartStore>(std::move(list));
        gen.store = parts.get();
        if (hooks.note) hooks.note("assembling " + std::to_string(n_parts) + " parts from checkpoint " + checkpoint_dir);
    } else if (!checkpoint_dir.empty()) {
        // The same command on the same scene (and embedded geometry) resumes;
        // anything else is refused before tracing. A part (--part K/N) is a
        // checkpoint of its own in DIR/part-K-of-N, of its cells only.
        CheckpointKey key;
        key.command = command;
        key.geometry = fnv1a(mgf.data(), mgf.size(), scene_fingerprint(band.scene));
        const std::string where =
            o.part_n > 0 ? part_dir(checkpoint_dir, o.part_k, o.part_n).string() : checkpoint_dir;
        if (o.part_n > 0) {
            std::error_code ec;
            std::filesystem::create_directories(checkpoint_dir, ec);
            gen.only_cells = part_cells(make_basis(gen).incident_count(), o.part_k, o.part_n);
        }
        checkpoint = std::make_unique<Checkpoint>(where, key, gen);
        gen.store = checkpoint.get();
        if (checkpoint->resumed() > 0) {
            resumed = "  (" + std::to_string(checkpoint->resumed()) + " of " +
                      std::to_string(checkpoint->total_cells()) + " cells resumed)";
            if (hooks.note)
                hooks.note("resuming from checkpoint " + checkpoint_dir + ": " + std::to_string(checkpoint->resumed()) +
                           " of " + std::to_string(checkpoint->total_cells()) + " incident cells done");
        }
    }
    std::atomic<std::uint64_t> done{0};
    gen.progress = &done;
    gen.cancel = hooks.cancel;
    const IncidentBasis basis = make_basis(gen);
    std::uint64_t nx, ny;
    aperture_strata(gen.samples, gen.box.hi.x - gen.box.lo.x, gen.box.hi.y - gen.box.lo.y, nx, ny);
    const std::uint64_t cells = gen.only_cells.empty() ? std::uint64_t(basis.incident_count()) : gen.only_cells.size();
    const std::uint64_t total = cells * nx * ny * (int(gen.backward) + int(gen.forward));
    const std::uint64_t resumed_photons = checkpoint ? checkpoint->resumed() * nx * ny : 0;
    std::shared_ptr<void> watcher;
    if (hooks.start_band) watcher = hooks.start_band(done, total, resumed_photons, label + resumed);
    if (gen.target_error > 0) {
        // The target applies to the blocks written, trees at their leaves.
        gen.block_errors = [&o, &band](const GenerateResult& r) { return block_errors(r, o.pkg, &band.y_trees); };
        gen.on_round = [&](const GenerateConfig::RoundReport& rr) {
            if (!hooks.round) return;
            hooks.round(rr.photons + rr.next_photons, "  round " + std::to_string(rr.round + 1) + ": error " +
                                                          percent(rr.worst) + " (target " +
                                                          percent(gen.target_error) + ")");
        };
    }
    return generate(band.scene, gen);
}

ThermalIr thermal_ir(const GenerateResult& r) {
    const RunSummary f = r.summary(*r.run(RunSide::forward));
    const RunSummary b = r.summary(*r.run(RunSide::backward));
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

std::string block_name(const BlockError& e) {
    const bool back = e.side == RunSide::backward;
    return std::string(e.transmission ? "Transmission " : "Reflection ") + (back ? "Back" : "Front");
}

std::string percent(double f) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3g%%", 100 * f);
    return buf;
}

const char* basis_name(const GenerateConfig& c) {
    switch (c.basis) {
    case BasisKind::tree3: return "TensorTree3";
    case BasisKind::tree4: return "TensorTree4";
    default: break;
    }
    return c.klems == KlemsKind::Half ? "Klems half" : c.klems == KlemsKind::Quarter ? "Klems quarter" : "Klems full";
}

const char* zero_reason(const BlockError& e, bool diffuse) {
    if (!diffuse) return ": directions no path reaches (no Lambertian part scatters into them)";
    return e.transmission ? ": directions no photon reached (blocked by the geometry, or too few photons: raise -c)"
                          : ": regions no photon reached at all (too few photons: raise -c)";
}

// The thread count, the verbosity, where the file goes and whether the run was
// resumable are not properties of the data: leaving them out keeps the file
// byte-identical whatever the thread count and however often the run was
// resumed (genbsdf.md §12 item 7). (The XML writer splits the "--" of long
// options, which a comment cannot hold.)
std::string join_args(const std::vector<std::string>& args) {
    std::string s;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if ((a == "-n" || a == "-o" || a == "--output" || a == "--checkpoint" || a == "--error-report" ||
             a == "--part") &&
            i + 1 < args.size()) {
            ++i;
            continue;
        }
        if (a == "--quiet") continue;
        if (!s.empty()) s += ' ';
        s += a;
    }
    return s;
}

std::string error_report(const JobResult& r) {
    std::vector<const GenerateResult*> rs;
    std::vector<std::vector<BlockError>> errors;
    std::vector<std::string> names;
    const bool banded = r.bands.size() > 1 || (!r.bands.empty() && !r.bands.front().file.empty());
    for (const BandRun& b : r.bands) {
        rs.push_back(&b.result);
        errors.push_back(b.errors);
        names.push_back(banded ? b.name : "");
    }
    std::string j = report_json(rs, errors, names);
    // The open fraction at normal incidence (WINDOW's PermeabilityFactor).
    if (!j.empty() && j.front() == '{')
        j.insert(1, r.openness_given ? std::string("\"openness\": \"given (-s eo=)\", ")
                                     : "\"openness\": {\"fraction\": " + json_number(r.openness.fraction) +
                                           ", \"sigma\": " + json_number(r.openness.error) + "}, ");
    return j;
}

JobResult run(Options& o, const std::string& command, const JobHooks& hooks) {
    auto warn = [&hooks](const std::string& m) {
        if (hooks.warn) hooks.warn(m);
    };
    JobResult res;
    res.command = command;
    const bool lead = !o.gen.ranks || o.gen.ranks->rank() == 0;  // rank 0 writes
    // An output that cannot be written is refused before hours of tracing.
    if (!hooks.keep_xml && lead) {
        if (!o.output.empty()) check_output_path(o.output);
        if (!o.error_report.empty()) check_output_path(o.error_report);
    }

    // Every band's scene is read and compared before anything is traced.
    std::vector<BandRun>& bands = res.bands;
    if (o.bands.empty()) {
        if (o.inputs.empty()) throw InputError("no geometry: give at least one input file");
        bands.emplace_back();
        bands.back().scene = load(o, o.inputs, hooks);
    } else {
        for (const BandOption& b : o.bands) {
            BandRun run;
            run.name = b.name;
            run.spectrum = b.spectrum;
            run.ir = b.ir;
            run.file = b.file;
            std::vector<std::string> files{b.file};
            files.insert(files.end(), o.inputs.begin(), o.inputs.end());
            run.scene = load(o, files, hooks, b.spectrum, b.name);
            bands.push_back(std::move(run));
        }
    }
    for (const BandRun& b : bands)
        if (b.scene.triangle_count() == 0)
            throw InputError("no geometry: the input" + (b.file.empty() ? "" : " of band " + b.name) +
                             " holds no surfaces");
    for (std::size_t k = 1; k < bands.size(); ++k) {
        const std::string diff = first_geometry_difference(bands[0].scene, bands[k].scene);
        if (!diff.empty())
            throw InputError("band " + bands[k].name + " (" + bands[k].file + "): its geometry is not band " +
                             bands[0].name + "'s (" + bands[0].file + "): " + diff);
    }
    // The geometry (and, embedded, the materials) of the Visible band, else the
    // first band that has blocks.
    const BandRun* main_band = &bands.front();
    for (const BandRun& b : bands)
        if (!b.ir && (main_band->ir || b.spectrum == Spectrum::Visible)) main_band = &b;
    const Scene& scene = main_band->scene;

    Bounds box = scene.bounds();
    if (o.have_dim) {
        box.lo = {o.dim[0], o.dim[2], o.dim[4]};
        box.hi = {o.dim[1], o.dim[3], o.dim[5]};
    }
    const DeviceCheck dc = check_device(box);
    for (const std::string& w : dc.warnings) warn(w);
    o.gen.box = box;

    // WINDOW's openness (issue 25): measured at normal incidence unless -s eo=
    // gives it; no ThermalConductivity unless --conductivity or -s c= does.
    {
        const std::string eo = given_field(o.pkg.field_specs, "eo"), pf = given_field(o.pkg.field_specs, "pf");
        // Extra fields are written after -s: only a field -s leaves out is added.
        // -s eo= gives PermeabilityFactor too, unless -s pf= gives it.
        const bool need_pf = pf.empty() && eo.empty(), need_eo = o.pkg.window6 && eo.empty();
        res.openness_given = !need_pf && !need_eo;
        if (!res.openness_given && lead) {
            const EmbreeDevice device;
            const EmbreeScene rt(device, scene);
            res.openness = measure_openness(scene, rt, box);
        }
        const std::string measured = fixed6(res.openness.fraction);
        if (pf.empty()) o.pkg.extra_fields.emplace_back("pf", eo.empty() ? measured : eo);
        if (need_eo) o.pkg.extra_fields.emplace_back("eo", measured);
        if (o.have_conductivity) o.pkg.extra_fields.emplace_back("c", o.conductivity_text);
        if (o.pkg.window6 && !o.have_conductivity && given_field(o.pkg.field_specs, "c").empty())
            warn("-W writes WINDOW 6's template ThermalConductivity 1, a placeholder that WinCalc computes U-factor "
                 "and SHGC from; give --conductivity K or -s c=K");
        bool ir = false;
        for (const BandOption& b : o.bands) ir = ir || b.ir;
        if (o.pkg.window6 && !ir && given_field(o.pkg.field_specs, "tir").empty())
            warn("-W writes WINDOW 6's template TIR 0.1 and emissivities 0.9 (placeholders); --band IR measures "
                 "them, -s tir=, ef=, eb= give them");
    }

    o.pkg.thickness = dc.thickness();
    o.pkg.width = dc.width();
    o.pkg.height = dc.height();
    o.pkg.threads = o.gen.threads;
    o.pkg.comments.push_back("Created by: genBSDF " + command);
    if (o.pkg.embed_geometry) {
        // §13: re-centred on the Z axis.
        char head[128];
        std::snprintf(head, sizeof head, "xf -t %.6f %.6f 0\n", -(box.lo.x + box.hi.x) / 2, -(box.lo.y + box.hi.y) / 2);
        o.pkg.mgf = std::string(head) + mgf_string(scene) + "xf\n";
    }

    for (BandRun& b : bands) {
        GenerateConfig gen = o.gen;
        if (b.ir) {  // both emissivities; no colour in the thermal IR
            gen.forward = gen.backward = true;
            gen.chroma = false;
        }
        const std::string dir = o.checkpoint.empty() || o.bands.empty() ? o.checkpoint : o.checkpoint + "/band-" + b.name;
        b.result = trace_band(b, gen, o, dir, command, o.pkg.mgf, hooks);
        // Coloured materials are weighted by their CIE Y, which is the
        // photopic (Visible) weighting; other bands' files should be grey.
        if (!o.bands.empty() && b.spectrum != Spectrum::Visible && b.result.rgb_transport)
            warn("band " + b.name + " (" + b.file +
                 ") has coloured materials: its values are their luminance (CIE Y) averages");
    }

    if (!lead) return res;  // rank 0 has the tallies and writes the file

    // --part K/N: the part's cells are in DIR/part-K-of-N; the file comes from
    // the same command without --part, once every part is there.
    if (o.part_n > 0) {
        if (hooks.note)
            hooks.note("part " + std::to_string(o.part_k) + "/" + std::to_string(o.part_n) + " saved in " +
                       (o.bands.empty() ? part_dir(o.checkpoint, o.part_k, o.part_n).string()
                                        : part_dir(o.checkpoint + "/band-*", o.part_k, o.part_n).string()) +
                       "; run the command without --part to assemble the file once every part is done");
        return res;
    }

    // Error estimates: the last round's for a target run, else computed now.
    for (BandRun& b : bands) {
        b.errors = b.result.errors.empty() || b.ir ? block_errors(b.result, o.pkg, &b.y_trees) : b.result.errors;
        if (!b.ir) o.pkg.comments.push_back(error_comment(b.result, b.errors, o.bands.empty() ? "" : b.name));
        if (b.result.target.target > 0 && !b.result.target.met) {
            std::string which;
            for (const BlockError& e : b.errors)
                which += (which.empty() ? "" : ", ") + block_name(e) + " " + percent(e.leaf_f_rms) +
                         (e.leaf_f_rms <= b.result.target.target ? " (met)" : " (not met)");
            warn((o.bands.empty() ? std::string() : "band " + b.name + ": ") +
                 (b.result.target.capped ? "--max-photons " + std::to_string(o.gen.max_photons) + " stopped the run"
                                         : "the run stopped after " + std::to_string(b.result.target.rounds) + " rounds") +
                 " before the target error " + percent(b.result.target.target) + ": " + which +
                 "; the file holds what was reached");
        }
    }

    std::vector<std::string> w;
    if (o.bands.empty()) {
        if (hooks.keep_xml) res.xml = bsdf_xml_string(bands.front().result, o.pkg, &bands.front().y_trees);
        else w = write_bsdf_xml(bands.front().result, o.pkg, o.output, &bands.front().y_trees);
    } else {
        std::vector<BandResult> out;
        for (const BandRun& b : bands) {
            if (!b.ir) {
                out.push_back({b.spectrum, &b.result, &b.y_trees});
                continue;
            }
            res.have_ir = true;
            res.ir = thermal_ir(b.result);
            o.pkg.extra_fields.emplace_back("ef", fixed6(res.ir.front));
            o.pkg.extra_fields.emplace_back("eb", fixed6(res.ir.back));
            o.pkg.extra_fields.emplace_back("tir", fixed6(res.ir.tir));
        }
        if (hooks.keep_xml) res.xml = bsdf_xml_string(out, o.pkg);
        else w = write_bsdf_xml(out, o.pkg, o.output);
    }
    for (const std::string& m : w) warn(m);
    if (!hooks.keep_xml && !o.error_report.empty()) write_output_file(o.error_report, error_report(res));
    if (!o.checkpoint.empty()) std::filesystem::remove_all(o.checkpoint);  // the output is complete
    return res;
}

}  // namespace bsdf::job
