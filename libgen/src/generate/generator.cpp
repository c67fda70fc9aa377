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

bool scene_is_grey(const Scene& scene) {
    return std::all_of(scene.materials.begin(), scene.materials.end(), [](const Material& m) { return m.is_grey(); });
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

std::uint64_t tally_bytes(const GenerateConfig& c) {
    check_resolution(c);
    const IncidentBasis b = make_basis(c);
    const std::uint64_t cells = std::uint64_t(b.incident_count()) * std::uint64_t(b.exiting_count());
    const std::uint64_t runs = std::uint64_t(int(c.backward) + int(c.forward));
    return runs * std::uint64_t(Slots(c.chroma, c.bin_variance).stride) * cells * sizeof(float);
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

GenerateResult generate(const Scene& scene, const GenerateConfig& config) {
    const auto start = std::chrono::steady_clock::now();
    if (!config.backward && !config.forward) throw UsageError("Must have at least one of +forward or +backward");
    const Bounds& box = config.box;
    const double width = box.hi.x - box.lo.x, height = box.hi.y - box.lo.y;
    if (!(width > 0) || !(height > 0))
        throw UsageError("the aperture (x and y extent of the bounding box) has no area");
    if (config.samples < 1) throw UsageError("-c needs at least one sample");
    if (config.samples > 1000000000) throw UsageError("-c is limited to 10^9 photons per incident direction");
    GenerateResult res;
    res.basis = make_basis(config);
    aperture_strata(config.samples, width, height, res.nx, res.ny);
    res.photons_per_cell = res.nx * res.ny;
    const std::uint64_t ns = res.photons_per_cell;
    const int n_in = res.basis.incident_count(), n_out = res.basis.exiting_count();
    const Slots slots(config.chroma, config.bin_variance);
    TraceConfig trace = config.trace;
    trace.colour = trace.colour || config.chroma || !scene_is_grey(scene);
    res.rgb_transport = trace.colour;

    // More threads than cores only oversubscribes (and makes TBB warn); the result
    // is the same for any count.
    const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
    const int threads = config.threads > 0 ? std::min(config.threads, cores) : cores;

    // Memory: the tallies, and per incident cell in flight (one per thread) the
    // photon permutation and a group of batch tallies.
    const std::uint64_t per_cell = ns * sizeof(std::uint32_t) +
                                   std::min(kGroup, (ns + kBatch - 1) / kBatch) * std::uint64_t(n_out) *
                                       std::uint64_t(slots.stride) * sizeof(double);
    const std::uint64_t need = tally_bytes(config) + std::uint64_t(threads) * per_cell, have = physical_memory();
    if (have > 0 && need > have / 10 * 8)
        throw UsageError("this run needs " + std::to_string(need / (1 << 20)) +
                         " MiB (tallies, and per thread the photon order and batch tallies of a cell), more than "
                         "this machine's memory (" + std::to_string(have / (1 << 20)) + " MiB)");

    EmbreeDevice device;
    EmbreeScene rt(device, scene);
    const PhotonTracer tracer(scene, rt, box, trace);

    std::vector<char> wanted(n_in, config.only_cells.empty() ? 1 : 0);
    for (int b : config.only_cells)
        if (b >= 0 && b < n_in) wanted[b] = 1;

    tbb::task_arena arena(threads);

    for (RunSide side : {RunSide::backward, RunSide::forward}) {
        if (side == RunSide::backward ? !config.backward : !config.forward) continue;
        RunTally run;
        run.side = side;
        run.n_in = n_in;
        run.n_out = n_out;
        const std::size_t cells = std::size_t(n_in) * n_out;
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
        run.cells.assign(n_in, CellTally{});
        const std::uint64_t run_id = side == RunSide::backward ? 0 : 1;
        const double z_start = side == RunSide::backward ? box.hi.z + 1e-5 : box.lo.z - 1e-5;
        const int trans_sign = travel_sign(side);  // transmitted light keeps travelling this way
        const std::uint64_t nbatch = (ns + kBatch - 1) / kBatch;
        std::vector<std::uint64_t> cell_rays(n_in, 0);

        auto trace_cell = [&](int b) {
            // Per cell: random shifts of the two point sets and the permutation that
            // pairs positions with directions (Fisher-Yates).
            std::vector<std::uint32_t> perm(ns);
            std::iota(perm.begin(), perm.end(), 0u);
            Rng prng = Rng::for_item(config.seed, run_id, std::uint64_t(b), ~std::uint64_t(0));
            for (std::uint64_t k = ns; k > 1; --k) std::swap(perm[k - 1], perm[prng.below(std::uint32_t(k))]);
            const R2Shift pos_shift{prng.next_u64(), prng.next_u64()}, dir_shift{prng.next_u64(), prng.next_u64()};

            auto trace_batch = [&](std::uint64_t bi, BatchTally& t) {
                t.init(n_out, slots.stride);
                const std::uint64_t k0 = bi * kBatch, k1 = std::min(ns, k0 + kBatch);
                // Every end of a photon's path tree lands in the sink; the photon's
                // own T and R (sums over its children) feed the error estimates.
                // One sink per batch: a std::function of this size allocates.
                double pt = 0, pr_ = 0;
                const PhotonTracer::PathSink sink = [&](const PhotonResult& pr) {
                    // Visible: the Y of the path's RGB, or its scalar weight in grey.
                    const double w = trace.colour ? luminance(pr.rgb) : pr.weight;
                    if (pr.fate == Fate::absorbed) { t.absorbed += w; return; }
                    const int j = pr.fate == Fate::escaped ? res.basis.exit_bin(pr.direction) : -1;
                    if (j < 0) { t.lost += w; return; }
                    const bool transmitted = (pr.direction.z > 0 ? 1 : -1) == trans_sign;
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
                for (std::uint64_t k = k0; k < k1; ++k) {
                    Rng rng = Rng::for_item(config.seed, run_id, std::uint64_t(b), k);
                    const Point2 a = r2_point(k, pos_shift);
                    const double px = box.lo.x + a.x * width, py = box.lo.y + a.y * height;
                    const Point2 u = r2_point(perm[k], dir_shift);
                    const Vec3 dir = res.basis.sender_direction(b, u, side);
                    pt = pr_ = 0;
                    tracer.trace(Vec3{px, py, z_start}, dir, rng, t.rays, sink);
                    t.t += pt; t.t2 += pt * pt;
                    t.r += pr_; t.r2 += pr_ * pr_;
                }
                if (config.progress) config.progress->fetch_add(k1 - k0, std::memory_order_relaxed);
            };
            // Batches run kGroup at a time and are added in batch order, so that
            // memory stays bounded for any -c and the sum does not depend on threads.
            BatchTally sum;
            std::vector<BatchTally> group(std::size_t(std::min(kGroup, nbatch)));
            for (std::uint64_t g0 = 0; g0 < nbatch; g0 += kGroup) {
                const std::uint64_t g1 = std::min(nbatch, g0 + kGroup);
                if (g1 - g0 == 1)
                    trace_batch(g0, group[0]);
                else
                    tbb::parallel_for(g0, g1, [&](std::uint64_t bi) { trace_batch(bi, group[bi - g0]); });
                for (std::uint64_t bi = g0; bi < g1; ++bi) {
                    if (bi == 0)
                        sum = group[0];
                    else
                        sum.add(group[bi - g0]);
                }
            }

            const double inv = 1.0 / double(ns);
            for (int j = 0; j < n_out; ++j) {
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
            cell_rays[b] = sum.rays;
            CellTally& c = run.cells[b];
            c.account = {sum.t * inv, sum.r * inv, sum.absorbed * inv, sum.lost * inv};
            if (ns > 1) {
                const double mt = sum.t * inv, mr = sum.r * inv;
                c.transmitted_error = std::sqrt(std::max(0.0, sum.t2 * inv - mt * mt) / double(ns - 1));
                c.reflected_error = std::sqrt(std::max(0.0, sum.r2 * inv - mr * mr) / double(ns - 1));
            }
        };
        arena.execute([&] {
            tbb::parallel_for(0, n_in, [&](int b) {
                if (wanted[b]) trace_cell(b);
            });
        });
        device.check("tracing");
        std::uint64_t traced = 0;
        for (int b = 0; b < n_in; ++b) traced += wanted[b] ? ns : 0;
        res.photons += traced;
        for (std::uint64_t x : cell_rays) res.rays += x;
        res.runs.push_back(std::move(run));
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return res;
}

}  // namespace bsdf
