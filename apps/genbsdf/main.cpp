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
//
// The run itself (bands, checkpoints, error estimates, the XML and the error
// report) is libgen/job/genbsdf_job.h, which the Python package calls too; this
// file holds the progress bar and the summary on stderr.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <map>
#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <libgen/generate/ranks.h>
#include <libgen/job/genbsdf_job.h>
#include <libgen/job/job_farm.h>
#include <libgen/job/genbsdf_options.h>
#include <libreduce/core/error.h>
#ifdef FASTBSDF_MPI
#include <libgen/mpi/mpi_session.h>
#endif

namespace {

using namespace bsdf::job;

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

void print_summary(const bsdf::GenerateResult& r, const std::vector<bsdf::BlockError>& errors, const bsdf::job::Options& o,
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
    for (const bsdf::RankFigures& f : r.ranks)
        std::fprintf(stderr,
                     "genbsdf: rank %d (%s, %d thread%s): %llu photons, %.3g photons/s, busy %.0f %%, %.3g MB to and "
                     "from rank 0\n",
                     f.rank, f.host.c_str(), f.threads, f.threads == 1 ? "" : "s", (unsigned long long)f.photons,
                     f.photons / std::max(r.seconds, 1e-9), 100 * f.busy / std::max(r.seconds * f.threads, 1e-9),
                     f.bytes * 1e-6);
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

}  // namespace

// genbsdf --jobs FILE [--quiet] (job_farm.h): the task farm, in this process or
// over the ranks of an MPI job (rank 0 prints the outcomes).
int run_farm(int argc, char** argv, bsdf::RankLink* ranks) {
    std::string file;
    bool quiet = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--jobs" && i + 1 < argc) file = argv[++i];
        else if (a == "--quiet") quiet = true;
        else {
            std::fprintf(stderr, "genbsdf: error: --jobs FILE takes no other options ('%s'): each line has its own\n",
                         a.c_str());
            return 2;
        }
    }
    if (file.empty()) {
        std::fprintf(stderr, "genbsdf: error: --jobs needs a file of genbsdf command lines\n");
        return 2;
    }
    try {
        std::vector<FarmJob> jobs = read_jobs(file);
        JobHooks hooks;
        hooks.warn = [](const std::string& m) { std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str()); };
        if (!quiet) hooks.note = [](const std::string& m) { std::fprintf(stderr, "genbsdf: %s\n", m.c_str()); };
        std::map<int, std::string> out_of;
        for (const FarmJob& j : jobs) out_of[j.line] = j.options.output;
        const std::size_t n = jobs.size();
        const std::vector<FarmOutcome> res = run_jobs(file, std::move(jobs), hooks, ranks);
        if (ranks && ranks->rank() != 0) return 0;  // rank 0 reports every job
        std::string failed;
        int nfailed = 0;
        for (const FarmOutcome& r : res) {
            if (r.ok) {
                if (!quiet)
                    std::fprintf(stderr, "genbsdf: %s:%d: done in %.2f s: %s\n", file.c_str(), r.line, r.seconds,
                                 out_of[r.line].c_str());
            } else {
                std::fprintf(stderr, "genbsdf: %s:%d: error: %s\n", file.c_str(), r.line, r.error.c_str());
                failed += (failed.empty() ? "" : ", ") + std::to_string(r.line);
                ++nfailed;
            }
        }
        std::fprintf(stderr, "genbsdf: --jobs %s: %zu job%s, %d failed%s\n", file.c_str(), n, n == 1 ? "" : "s",
                     nfailed, nfailed ? (" (line" + std::string(nfailed > 1 ? "s " : " ") + failed + ")").c_str() : "");
        return nfailed ? 1 : 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "genbsdf: error: %s\n", e.what());
        return 1;
    }
}

// A rank other than 0 failed. Most failures (bad options, unreadable input) are
// every rank's, and rank 0 reports them and ends the job: this rank waits for
// that before saying its own, so that one line is printed, not one per rank.
int rank_failed(const bsdf::RankLink& ranks, const std::string& why) {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    std::fprintf(stderr, "genbsdf: rank %d: error: %s\n", ranks.rank(), why.c_str());
    return 1;
}

// One genbsdf, or one rank of an MPI job (`ranks`): the other ranks trace for
// rank 0, which prints and writes; they print nothing but their own errors.
int run_main(int argc, char** argv, bsdf::RankLink* ranks) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool lead = !ranks || ranks->rank() == 0;
    try {
        Options o = parse(argc, argv);
        o.gen.ranks = ranks;
        if (!lead) {
            o.quiet = true;
            run(o, join_args(std::vector<std::string>(argv + 1, argv + argc)), JobHooks{});
            return 0;
        }
        for (const std::string& w : o.warnings) std::fprintf(stderr, "genbsdf: warning: %s\n", w.c_str());
        JobHooks hooks;
        hooks.warn = [](const std::string& m) { std::fprintf(stderr, "genbsdf: warning: %s\n", m.c_str()); };
        if (!o.quiet) hooks.note = [](const std::string& m) { std::fprintf(stderr, "genbsdf: %s\n", m.c_str()); };
        // The progress bar, on a terminal; a target run's rounds update its total.
        Progress* bar = nullptr;
        if (!o.quiet && isatty(2)) {
            hooks.start_band = [&bar](std::atomic<std::uint64_t>& done, std::uint64_t total, std::uint64_t resumed,
                                      const std::string& label) {
                auto p = std::make_shared<Progress>(done, total, resumed, label);
                bar = p.get();
                return std::shared_ptr<void>(p, p.get());
            };
            hooks.round = [&bar](std::uint64_t total, const std::string& status) {
                if (bar) bar->round(total, status);
            };
        }
        const JobResult r = run(o, join_args(std::vector<std::string>(argv + 1, argv + argc)), hooks);
        bar = nullptr;
        if (!o.quiet && o.part_n == 0) {  // a part writes nothing and has no summary
            if (r.have_ir)
                std::fprintf(stderr,
                             "genbsdf: band IR: TIR %.6f +- %.2g, EmissivityFront %.6f +- %.2g, "
                             "EmissivityBack %.6f +- %.2g (1 - T - R, hemispherical)\n",
                             r.ir.tir, r.ir.tir_error, r.ir.front, r.ir.front_error, r.ir.back, r.ir.back_error);
            for (const BandRun& b : r.bands) {
                if (!o.bands.empty()) std::fprintf(stderr, "genbsdf: band %s (%s)\n", b.name.c_str(), b.file.c_str());
                print_summary(b.result, b.errors, o,
                              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
            }
            if (!r.openness_given)
                std::fprintf(stderr, "genbsdf: open fraction at normal incidence %.4f +- %.4f (PermeabilityFactor%s)\n",
                             r.openness.fraction, r.openness.error, o.pkg.window6 ? ", EffectiveOpennessFraction" : "");
        }
        return 0;
    } catch (const Usage& u) {
        if (!lead) return u.why.empty() ? 0 : rank_failed(*ranks, u.why);
        if (u.why.empty()) {  // --help, on stdout
            std::printf("%s\n%s", kUsage, kHelp);
            return 0;
        }
        std::fprintf(stderr, "genbsdf: error: %s\n", u.why.c_str());
        std::fprintf(stderr, "%s\n", kUsage);
        return 2;
    } catch (const std::exception& e) {
        if (!lead) return rank_failed(*ranks, e.what());
        std::fprintf(stderr, "genbsdf: error: %s\n", e.what());
        return 1;
    }
}

int main(int argc, char** argv) {
    // Started by mpirun (or srun): one run over all the ranks.
#ifdef FASTBSDF_MPI
    std::unique_ptr<bsdf::MpiSession> mpi;
    if (bsdf::launched_by_mpi()) {
        try {
            mpi = std::make_unique<bsdf::MpiSession>(argc, argv);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "genbsdf: error: %s\n", e.what());
            return 2;
        }
    }
    bsdf::RankLink* ranks = mpi ? &mpi->link() : nullptr;
#else
    if (bsdf::launched_by_mpi()) {
        std::fprintf(stderr, "genbsdf: error: started by an MPI launcher, but this genbsdf was built without MPI "
                             "(install libopenmpi-dev and rebuild, or run it without mpirun)\n");
        return 2;
    }
    bsdf::RankLink* ranks = nullptr;
#endif
    // A farm's ranks all return (a failed job is an outcome, not a hang).
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--jobs") return run_farm(argc, argv, ranks);
    const int rc = run_main(argc, argv, ranks);
#ifdef FASTBSDF_MPI
    // A failed rank ends the job: the others may be waiting for it.
    if (rc != 0 && ranks && ranks->size() > 1) mpi->abort(rc);
#endif
    return rc;
}
