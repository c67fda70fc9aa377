#include <libgen/generate/generator.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>
#include <thread>

#include <unistd.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <libgen/trace/embree_scene.h>
#include <libgen/scene/scene.h>
#include <libreduce/core/error.h>

namespace bsdf {

namespace {

// Photons per batch: the unit of parallel work inside one incident cell. Fixed, so
// the summation order does not depend on the thread count.
constexpr std::uint64_t kBatch = 2048;
// Batches in flight per incident cell (their tallies are held until added).
constexpr std::uint64_t kGroup = 16;

// Grey when every material a triangle uses, on either side, is grey (defined but
// unused materials do not count).
bool scene_is_grey(const Scene& scene) {
    std::vector<char> used(scene.materials.size(), 0);
    for (const Triangle& t : scene.triangles) used[t.material[0]] = used[t.material[1]] = 1;
    for (std::size_t k = 0; k < used.size(); ++k)
        if (used[k] && !scene.materials[k].is_grey()) return false;
    return true;
}

std::uint64_t physical_memory() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : 0;
}

// The dense tally of one batch: per exiting bin, the sums for each array, then the
// per-photon moments of the account.
struct BatchTally {
    int n_out = 0, stride = 0;
    std::vector<double> bins;  // [j*stride + a]
    double t = 0, t2 = 0, r = 0, r2 = 0, absorbed = 0, lost = 0;
    std::uint64_t rays = 0;
    void init(int n, int s) {  // a zero tally (buffers are reused from group to group)
        t = t2 = r = r2 = absorbed = lost = 0;
        rays = 0;
        n_out = n;
        stride = s;
        bins.assign(std::size_t(n) * s, 0.0);
    }
    void add(const BatchTally& o) {
        for (std::size_t i = 0; i < bins.size(); ++i) bins[i] += o.bins[i];
        t += o.t; t2 += o.t2; r += o.r; r2 += o.r2; absorbed += o.absorbed; lost += o.lost;
        rays += o.rays;
    }
};

// Array slots inside BatchTally::bins.
struct Slots {
    int stride = 2;
    int ty = 0, ry = 1, tx = -1, tz = -1, rx = -1, rz = -1, ty2 = -1, ry2 = -1;
    Slots(bool colour, bool var) {
        int k = 2;
        if (colour) { tx = k++; tz = k++; rx = k++; rz = k++; }
        if (var) { ty2 = k++; ry2 = k++; }
        stride = k;
    }
};

// Point k of the R2 sequence (rng.h) rotated by a random shift (Cranley-Patterson),
// which keeps every point uniformly distributed. Its 1-D projections are evenly
// spread at every scale, so start points are uniform even modulo the pitch of a
// periodic device, where a coarse jittered grid would not be.
struct R2Shift {
    std::uint64_t x = 0, y = 0;
};
Point2 r2_point(std::uint64_t k, R2Shift s) {
    return {u64_to_unit(k * kR2Step1 + s.x), u64_to_unit(k * kR2Step2 + s.y)};
}

// Tensor-tree resolutions 2^1 .. 2^12 per axis (2^12: 2.8e14 cells, beyond any
// machine's memory; the memory check refuses what does not fit).
void check_resolution(const GenerateConfig& c) {
    if (c.basis != BasisKind::klems && (c.log2_res < 1 || c.log2_res > 12))
        throw UsageError("tensor-tree resolution 2^" + std::to_string(c.log2_res) + " is out of range (1..12)");
}

}  // namespace

void aperture_strata(std::uint64_t samples, double width, double height, std::uint64_t& nx, std::uint64_t& ny) {
    nx = std::uint64_t(std::sqrt(double(samples) * width / height) + 1);
    ny = std::uint64_t(double(samples) / double(nx) + 1);
}

IncidentBasis make_basis(const GenerateConfig& c) {
    switch (c.basis) {
    case BasisKind::klems: return IncidentBasis::klems(c.klems);
    case BasisKind::tree4: return IncidentBasis::tree4(c.log2_res);
    case BasisKind::tree3: return IncidentBasis::tree3(c.log2_res);
    }
    return IncidentBasis::klems(c.klems);
}

int tally_arrays(const GenerateConfig& c) { return Slots(c.chroma, c.bin_variance).stride; }

std::uint64_t tally_bytes(const GenerateConfig& c) {
    check_resolution(c);
    const IncidentBasis b = make_basis(c);
    const std::uint64_t cells = std::uint64_t(b.incident_count()) * std::uint64_t(b.exiting_count());
    const std::uint64_t runs = std::uint64_t(int(c.backward) + int(c.forward));
    return runs * std::uint64_t(tally_arrays(c)) * cells * sizeof(float);
}

RunSummary GenerateResult::summary(const RunTally& run) const {
    RunSummary s;
    double wsum = 0, vt = 0, vr = 0;
    double worst = -1;
    for (int b = 0; b < run.n_in; ++b) {
        const double w = basis.incident_weight(b);
        const CellTally& c = run.cells[b];
        s.hemi_t += w * c.account.transmitted;
        s.hemi_r += w * c.account.reflected;
        vt += w * w * c.transmitted_error * c.transmitted_error;
        vr += w * w * c.reflected_error * c.reflected_error;
        wsum += w;
        const double dev = std::fabs(c.account.sum() - 1);
        if (dev > worst) { worst = dev; s.worst = c.account; }
    }
    if (wsum > 0) {
        s.hemi_t /= wsum;
        s.hemi_r /= wsum;
        s.hemi_t_error = std::sqrt(vt) / wsum;
        s.hemi_r_error = std::sqrt(vr) / wsum;
    }
    const std::vector<int> nc = basis.normal_cells();
    for (int b : nc) {
        s.normal_t += run.cells[b].account.transmitted / nc.size();
        s.normal_r += run.cells[b].account.reflected / nc.size();
    }
    return s;
}

namespace {

// Step 1, the plan: what generate() will trace, checked before anything is
// allocated (sample counts of §4, the tally layout, threads and memory).
struct Plan {
    IncidentBasis basis;
    std::uint64_t nx = 0, ny = 0, ns = 0;  // aperture strata and photons per cell
    int n_in = 0, n_out = 0;
    Slots slots{false, false};
    TraceConfig trace;  // with RGB transport decided for this scene
    int threads = 1;
    double width = 0, height = 0;
};

Plan plan_runs(const Scene& scene, const GenerateConfig& config) {
    if (!config.backward && !config.forward) throw UsageError("Must have at least one of +forward or +backward");
    const Bounds& box = config.box;
    Plan p;
    p.width = box.hi.x - box.lo.x;
    p.height = box.hi.y - box.lo.y;
    if (!(p.width > 0) || !(p.height > 0))
        throw UsageError("the aperture (x and y extent of the bounding box) has no area");
    if (config.samples < 1) throw UsageError("-c needs at least one sample");
    if (config.samples > 1000000000) throw UsageError("-c is limited to 10^9 photons per incident direction");
    p.basis = make_basis(config);
    aperture_strata(config.samples, p.width, p.height, p.nx, p.ny);
    p.ns = p.nx * p.ny;
    p.n_in = p.basis.incident_count();
    p.n_out = p.basis.exiting_count();
    p.slots = Slots(config.chroma, config.bin_variance);
    p.trace = config.trace;
    p.trace.colour = p.trace.colour || config.chroma || !scene_is_grey(scene);

    // More threads than cores only oversubscribes (and makes TBB warn); the result
    // is the same for any count.
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    p.threads = config.threads > 0 ? std::min(config.threads, cores) : cores;

    // Memory: the tallies, and per incident cell in flight (one per thread) the
    // photon permutation and a group of batch tallies.
    const std::uint64_t per_cell = p.ns * sizeof(std::uint32_t) +
                                   std::min(kGroup, (p.ns + kBatch - 1) / kBatch) * std::uint64_t(p.n_out) *
                                       std::uint64_t(p.slots.stride) * sizeof(double);
    const std::uint64_t need = tally_bytes(config) + std::uint64_t(p.threads) * per_cell, have = physical_memory();
    if (have > 0 && need > have / 10 * 8)
        throw UsageError("this run needs " + std::to_string(need / (1 << 20)) +
                         " MiB (tallies, and per thread the photon order and batch tallies of a cell), more than "
                         "this machine's memory (" + std::to_string(have / (1 << 20)) + " MiB)");
    return p;
}

// An empty run: zero tallies of the sizes the plan gives.
RunTally empty_run(RunSide side, const Plan& p, const GenerateConfig& config) {
    RunTally run;
    run.side = side;
    run.n_in = p.n_in;
    run.n_out = p.n_out;
    const std::size_t cells = std::size_t(p.n_in) * p.n_out;
    run.trans.assign(cells, 0.0f);
    run.refl.assign(cells, 0.0f);
    if (config.chroma) {
        run.trans_x.assign(cells, 0.0f);
        run.trans_z.assign(cells, 0.0f);
        run.refl_x.assign(cells, 0.0f);
        run.refl_z.assign(cells, 0.0f);
    }
    if (config.bin_variance) {
        run.trans_var.assign(cells, 0.0f);
        run.refl_var.assign(cells, 0.0f);
    }
    run.cells.assign(p.n_in, CellTally{});
    return run;
}

// Step 2, one incident cell of one run: its photons in fixed batches, each batch
// into its own tally.
class CellTracer {
public:
    CellTracer(const Plan& plan, const GenerateConfig& config, const PhotonTracer& tracer, RunSide side)
        : plan_(plan), config_(config), tracer_(tracer), side_(side), run_id_(side == RunSide::backward ? 0 : 1),
          z_start_(side == RunSide::backward ? config.box.hi.z + 1e-5 : config.box.lo.z - 1e-5),
          trans_sign_(travel_sign(side)) {}

    // Per cell: random shifts of the two point sets and the permutation that pairs
    // positions with directions (Fisher-Yates).
    void start_cell(int b) {
        b_ = b;
        perm_.resize(plan_.ns);
        std::iota(perm_.begin(), perm_.end(), 0u);
        Rng prng = Rng::for_item(config_.seed, run_id_, std::uint64_t(b), ~std::uint64_t(0));
        for (std::uint64_t k = plan_.ns; k > 1; --k) std::swap(perm_[k - 1], perm_[prng.below(std::uint32_t(k))]);
        pos_shift_ = {prng.next_u64(), prng.next_u64()};
        dir_shift_ = {prng.next_u64(), prng.next_u64()};
    }

    // Photons [bi*kBatch, (bi+1)*kBatch) of the cell into `t`. Every end of a
    // photon's path tree lands in the sink; the photon's own T and R (sums over its
    // children) feed the error estimates.
    void trace_batch(std::uint64_t bi, BatchTally& t) const {
        const Slots& slots = plan_.slots;
        t.init(plan_.n_out, slots.stride);
        const std::uint64_t k0 = bi * kBatch, k1 = std::min(plan_.ns, k0 + kBatch);
        const bool rgb = plan_.trace.colour;
        // One sink per batch: a std::function of this size allocates.
        double pt = 0, pr_ = 0;
        const PhotonTracer::PathSink sink = [&](const PhotonResult& pr) {
            // Visible: the Y of the path's RGB, or its scalar weight in grey.
            const double w = rgb ? luminance(pr.rgb) : pr.weight;
            if (pr.fate == Fate::absorbed) { t.absorbed += w; return; }
            const int j = pr.fate == Fate::escaped ? plan_.basis.exit_bin(pr.direction) : -1;
            if (j < 0) { t.lost += w; return; }
            const bool transmitted = (pr.direction.z > 0 ? 1 : -1) == trans_sign_;
            double* bin = &t.bins[std::size_t(j) * slots.stride];
            if (transmitted) {
                bin[slots.ty] += w;
                pt += w;
                if (slots.tx >= 0) { bin[slots.tx] += cie_X(pr.rgb); bin[slots.tz] += cie_Z(pr.rgb); }
                if (slots.ty2 >= 0) bin[slots.ty2] += w * w;
            } else {
                bin[slots.ry] += w;
                pr_ += w;
                if (slots.rx >= 0) { bin[slots.rx] += cie_X(pr.rgb); bin[slots.rz] += cie_Z(pr.rgb); }
                if (slots.ry2 >= 0) bin[slots.ry2] += w * w;
            }
        };
        const Bounds& box = config_.box;
        for (std::uint64_t k = k0; k < k1; ++k) {
            Rng rng = Rng::for_item(config_.seed, run_id_, std::uint64_t(b_), k);
            const Point2 a = r2_point(k, pos_shift_);
            const double px = box.lo.x + a.x * plan_.width, py = box.lo.y + a.y * plan_.height;
            const Point2 u = r2_point(perm_[k], dir_shift_);
            const Vec3 dir = plan_.basis.sender_direction(b_, u, side_);
            pt = pr_ = 0;
            tracer_.trace(Vec3{px, py, z_start_}, dir, rng, t.rays, sink);
            t.t += pt; t.t2 += pt * pt;
            t.r += pr_; t.r2 += pr_ * pr_;
        }
        if (config_.progress) config_.progress->fetch_add(k1 - k0, std::memory_order_relaxed);
    }

private:
    const Plan& plan_;
    const GenerateConfig& config_;
    const PhotonTracer& tracer_;
    RunSide side_;
    std::uint64_t run_id_;  // the run's number in every seed (backward 0, forward 1)
    double z_start_;
    int trans_sign_;
    int b_ = 0;
    std::vector<std::uint32_t> perm_;
    R2Shift pos_shift_, dir_shift_;
};

// Step 3, fold the batches: kGroup at a time, added in batch order, so that memory
// stays bounded for any -c and the sum does not depend on the thread count.
BatchTally fold_batches(const CellTracer& cell, std::uint64_t nbatch) {
    BatchTally sum;
    std::vector<BatchTally> group(std::size_t(std::min(kGroup, nbatch)));
    for (std::uint64_t g0 = 0; g0 < nbatch; g0 += kGroup) {
        const std::uint64_t g1 = std::min(nbatch, g0 + kGroup);
        if (g1 - g0 == 1)
            cell.trace_batch(g0, group[0]);
        else
            tbb::parallel_for(g0, g1, [&](std::uint64_t bi) { cell.trace_batch(bi, group[bi - g0]); });
        for (std::uint64_t bi = g0; bi < g1; ++bi) {
            if (bi == 0)
                sum = group[0];
            else
                sum.add(group[bi - g0]);
        }
    }
    return sum;
}

// Step 4, convert a cell's sums into flux fractions per bin (means over the Ns
// photons), their variances, and the cell's energy account with its errors.
void convert_cell(const BatchTally& sum, int b, const Plan& plan, RunTally& run) {
    const Slots& slots = plan.slots;
    const std::uint64_t ns = plan.ns;
    const double inv = 1.0 / double(ns);
    for (int j = 0; j < plan.n_out; ++j) {
        const double* bin = &sum.bins[std::size_t(j) * slots.stride];
        const std::size_t i = run.index(b, j);
        run.trans[i] = float(bin[slots.ty] * inv);
        run.refl[i] = float(bin[slots.ry] * inv);
        if (slots.tx >= 0) {
            run.trans_x[i] = float(bin[slots.tx] * inv);
            run.trans_z[i] = float(bin[slots.tz] * inv);
            run.refl_x[i] = float(bin[slots.rx] * inv);
            run.refl_z[i] = float(bin[slots.rz] * inv);
        }
        if (slots.ty2 >= 0 && ns > 1) {
            // Variance of the mean of Ns per-photon contributions.
            const double mt = bin[slots.ty] * inv, mr = bin[slots.ry] * inv;
            run.trans_var[i] = float(std::max(0.0, bin[slots.ty2] * inv - mt * mt) / double(ns - 1));
            run.refl_var[i] = float(std::max(0.0, bin[slots.ry2] * inv - mr * mr) / double(ns - 1));
        }
    }
    CellTally& c = run.cells[b];
    c.account = {sum.t * inv, sum.r * inv, sum.absorbed * inv, sum.lost * inv};
    if (ns > 1) {
        const double mt = sum.t * inv, mr = sum.r * inv;
        c.transmitted_error = std::sqrt(std::max(0.0, sum.t2 * inv - mt * mt) / double(ns - 1));
        c.reflected_error = std::sqrt(std::max(0.0, sum.r2 * inv - mr * mr) / double(ns - 1));
    }
}

}  // namespace

GenerateResult generate(const Scene& scene, const GenerateConfig& config) {
    const auto start = std::chrono::steady_clock::now();
    const Plan plan = plan_runs(scene, config);
    GenerateResult res;
    res.basis = plan.basis;
    res.nx = plan.nx;
    res.ny = plan.ny;
    res.photons_per_cell = plan.ns;
    res.rgb_transport = plan.trace.colour;
    res.threads = plan.threads;

    EmbreeDevice device;
    EmbreeScene rt(device, scene);
    const PhotonTracer tracer(scene, rt, config.box, plan.trace);

    std::vector<char> wanted(plan.n_in, config.only_cells.empty() ? 1 : 0);
    for (int b : config.only_cells)
        if (b >= 0 && b < plan.n_in) wanted[b] = 1;

    tbb::task_arena arena(plan.threads);
    const std::uint64_t nbatch = (plan.ns + kBatch - 1) / kBatch;
    for (RunSide side : {RunSide::backward, RunSide::forward}) {
        if (side == RunSide::backward ? !config.backward : !config.forward) continue;
        RunTally run = empty_run(side, plan, config);
        std::vector<std::uint64_t> cell_rays(plan.n_in, 0);
        arena.execute([&] {
            tbb::parallel_for(0, plan.n_in, [&](int b) {
                if (!wanted[b]) return;
                if (config.store && config.store->restore(side, b, run, cell_rays[b])) {
                    if (config.progress) config.progress->fetch_add(plan.ns, std::memory_order_relaxed);
                    return;
                }
                CellTracer cell(plan, config, tracer, side);
                cell.start_cell(b);
                const BatchTally sum = fold_batches(cell, nbatch);
                cell_rays[b] = sum.rays;
                convert_cell(sum, b, plan, run);
                if (config.store) config.store->save(side, b, run, cell_rays[b]);
            });
        });
        device.check("tracing");
        std::uint64_t traced = 0;
        for (int b = 0; b < plan.n_in; ++b) traced += wanted[b] ? plan.ns : 0;
        res.photons += traced;
        for (std::uint64_t x : cell_rays) res.rays += x;
        res.runs.push_back(std::move(run));
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return res;
}

}  // namespace bsdf
