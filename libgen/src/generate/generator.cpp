#include <libgen/generate/generator.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>

#include <unistd.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <libgen/generate/error_estimate.h>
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

// Whether a material a triangle uses scatters part of the light Lambertianly
// (GenerateResult::diffuse): a diffuse reflection or transmission at normal
// incidence, on either side.
bool scene_is_diffuse(const Scene& scene) {
    std::vector<char> used(scene.materials.size(), 0);
    for (const Triangle& t : scene.triangles) used[t.material[0]] = used[t.material[1]] = 1;
    for (std::size_t k = 0; k < used.size(); ++k) {
        if (!used[k]) continue;
        for (double z : {-1.0, 1.0}) {
            const Vec3 d{0, 0, z}, ng{0, 0, 1};
            Material::Choice scratch;
            const Material::Lobes& L = scene.materials[k].choice(d, ng, side_of(d, ng), scratch).L;
            if (luminance(L.diffuse_r) > 0 || luminance(L.diffuse_t) > 0) return true;
        }
    }
    return false;
}

std::uint64_t physical_memory() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : 0;
}

// Independent replicates of every cell's point sets (the error estimates): photon
// k belongs to replicate k mod kReplicates, whose positions and directions are a
// shifted R2 set of their own, so that the spread of the replicates' means gives
// the variance of the cell's mean (randomised quasi-Monte Carlo; per-photon
// moments would count the stratification of the points as noise).
constexpr int kReplicates = 8;

// Array slots inside BatchTally::bins: Y of T and R, CIE X and Z (colour), then
// with variances the replicates' Y sums of T (rt0 ..) and of R (rr0 ..). The
// RunTally arrays are Y, X, Z and (with variances) the variance of each Y mean.
struct Slots {
    int stride = 2, arrays = 2;
    int ty = 0, ry = 1, tx = -1, tz = -1, rx = -1, rz = -1, rt0 = -1, rr0 = -1;
    Slots(bool colour, bool var) {
        int k = 2;
        if (colour) { tx = k++; tz = k++; rx = k++; rz = k++; }
        arrays = k + (var ? 2 : 0);
        if (var) { rt0 = k; k += kReplicates; rr0 = k; k += kReplicates; }
        stride = k;
    }
};

// The dense tally of one batch: per exiting bin, the sums for each array, then the
// per-photon moments of the account.
struct BatchTally {
    int n_out = 0, stride = 0;
    std::vector<double> bins;  // [j*stride + a]
    double t = 0, t2 = 0, r = 0, r2 = 0, absorbed = 0, lost = 0;
    double rep_t[kReplicates] = {}, rep_r[kReplicates] = {};  // T and R sums per replicate
    // With CellTracer::within: the sums over photons of the variance of a photon's
    // bins among its own children (the part a larger split count would lower).
    double within_t = 0, within_r = 0;
    std::uint64_t rays = 0;
    void init(int n, int s) {  // a zero tally (buffers are reused from group to group)
        t = t2 = r = r2 = absorbed = lost = within_t = within_r = 0;
        for (int m = 0; m < kReplicates; ++m) rep_t[m] = rep_r[m] = 0;
        rays = 0;
        n_out = n;
        stride = s;
        bins.assign(std::size_t(n) * s, 0.0);
    }
    void add(const BatchTally& o) {
        for (std::size_t i = 0; i < bins.size(); ++i) bins[i] += o.bins[i];
        t += o.t; t2 += o.t2; r += o.r; r2 += o.r2; absorbed += o.absorbed; lost += o.lost;
        for (int m = 0; m < kReplicates; ++m) { rep_t[m] += o.rep_t[m]; rep_r[m] += o.rep_r[m]; }
        within_t += o.within_t; within_r += o.within_r;
        rays += o.rays;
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

// The baker's (tent) transform of a point, 1 - |2u - 1| per coordinate: it keeps
// a uniform point uniform, and makes a shifted lattice integrate a smooth
// non-periodic function with O(n^-2) error instead of O(n^-1) (Hickernell 2002,
// "Obtaining O(N^-2+e) convergence for lattice quadrature rules"). Photons'
// directions within an incident cell get it: a glass pane's T(theta) across a
// grazing Klems patch (0.6 to 0) is then averaged to 1e-4 by 200 photons
// (issue 24), where the shifted R2 set alone left 0.01.
Point2 tent(Point2 u) { return {1 - std::fabs(2 * u.x - 1), 1 - std::fabs(2 * u.y - 1)}; }

// The generating vector (1, g) of an n-point rank-1 lattice: g near n / phi (the
// Fibonacci lattices' choice, which spreads the points evenly in 2-D) and
// coprime with n, so that the n points have n distinct second coordinates.
std::uint64_t lattice_generator(std::uint64_t n) {
    if (n <= 2) return 1;
    std::uint64_t g = std::uint64_t(std::llround(double(n) * 0.6180339887498949));
    while (std::gcd(g, n) != 1) ++g;
    return g;
}

// p[0 .. n) = a random permutation of 0 .. n-1 (Fisher-Yates, drawing from rng).
void shuffled_range(std::uint32_t* p, std::uint64_t n, Rng& rng) {
    std::iota(p, p + n, 0u);
    for (std::uint64_t k = n; k > 1; --k) std::swap(p[k - 1], p[rng.below(std::uint32_t(k))]);
}

// n rounded up to whole multiples of the replicates, so that each gets its share.
std::uint64_t whole_replicates(std::uint64_t n) {
    const auto M = std::uint64_t(kReplicates);
    return (n + M - 1) / M * M;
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

int tally_arrays(const GenerateConfig& c) { return Slots(c.chroma, c.bin_variance).arrays; }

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
    if (std::isnan(config.target_error) || config.target_error < 0 || std::isinf(config.target_error))
        throw UsageError("the target error must be a positive number");
    if (config.target_error > 0 && config.store)
        throw UsageError("a checkpoint cannot be combined with a target error (its rounds are not saved)");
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
    // `split`: this cell's split count; `within`: also tally the children's share of
    // the photons' variance (BatchTally::within_t).
    CellTracer(const Plan& plan, const GenerateConfig& config, const PhotonTracer& tracer, RunSide side, int split,
               bool within)
        : plan_(plan), config_(config), tracer_(tracer), side_(side), run_id_(side == RunSide::backward ? 0 : 1),
          z_start_(side == RunSide::backward ? config.box.hi.z + 1e-5 : config.box.lo.z - 1e-5),
          trans_sign_(travel_sign(side)), split_(split), within_(within && split > 1) {}

    // Photons [first, first + count) of cell b, in sampling round `round`. Photon
    // k is point k / kReplicates of replicate k mod kReplicates: each replicate
    // has random shifts of its two point sets (drawn once per cell) and, per
    // round, a permutation that pairs the round's positions with its directions
    // (Fisher-Yates). Round 0 is photons [0, Ns).
    void start_cell(int b, std::uint64_t first, std::uint64_t count, int round) {
        b_ = b;
        first_ = first;
        count_ = count;
        Rng prng = Rng::for_item(config_.seed, run_id_, std::uint64_t(b), ~std::uint64_t(0));
        perm_.resize(count);
        split_perm_.resize(count);
        for (int m = 0; m < kReplicates; ++m) {
            rep_[m].pos = {prng.next_u64(), prng.next_u64()};
            // Replicate m's points of this round: i in [i0, i0 + n).
            const auto M = std::uint64_t(kReplicates), um = std::uint64_t(m);
            const std::uint64_t i0 = (first + (M - 1 - um)) / M, i1 = (first + count + (M - 1 - um)) / M;
            rep_[m].i0 = i0;
            rep_[m].offset = m == 0 ? 0 : rep_[m - 1].offset + rep_[m - 1].n;
            rep_[m].n = i1 - i0;
            Rng rr = Rng::for_item(config_.seed, run_id_, std::uint64_t(b),
                                   ~std::uint64_t(0) - 1 - std::uint64_t(round) * M - um);
            shuffled_range(perm_.data() + rep_[m].offset, rep_[m].n, rr);
            // The round's directions: a rank-1 lattice of its n points, randomly
            // shifted, through the tent transform (direction_point).
            Rng lr = Rng::for_item(config_.seed, 0x300 + run_id_, std::uint64_t(b), std::uint64_t(round) * M + um);
            rep_[m].lattice = {u64_to_unit(lr.next_u64()), u64_to_unit(lr.next_u64())};
            rep_[m].generator = lattice_generator(rep_[m].n);
            // The round's first-split points (SplitPoints): random shifts, and a
            // permutation that deals the photons their index: the photon's own
            // R2 index would tie its children's directions to its start point
            // (Kronecker sets alias with the slat pitch).
            Rng qr = Rng::for_item(config_.seed, 0x200 + run_id_, std::uint64_t(b), std::uint64_t(round) * M + um);
            rep_[m].split = {qr.next_u64(), qr.next_u64(), qr.next_u64(), 0, std::max<std::uint64_t>(1, rep_[m].n)};
            shuffled_range(split_perm_.data() + rep_[m].offset, rep_[m].n, qr);
        }
    }

    // Photons first + [bi*kBatch, (bi+1)*kBatch) of the cell into `t`. Every end
    // of a photon's path tree lands in the sink, and in its replicate's sums; the
    // photon's own T and R (sums over its children) feed the cells' dh errors.
    void trace_batch(std::uint64_t bi, BatchTally& t) const {
        const Slots& slots = plan_.slots;
        t.init(plan_.n_out, slots.stride);
        const std::uint64_t k0 = first_ + bi * kBatch, k1 = std::min(first_ + count_, k0 + kBatch);
        const bool rgb = plan_.trace.colour;
        const bool moments = slots.rt0 >= 0;
        // One sink per batch: a std::function of this size allocates.
        double pt = 0, pr_ = 0;
        int rep = 0;  // the photon's replicate
        // With within_: the photon's ends after a Lambertian event (the children of
        // its split, which a larger count makes more of) as (2 j + reflected,
        // weight), and the sums of their squared weights.
        std::vector<std::pair<std::uint32_t, double>> ends;
        double w2t = 0, w2r = 0;
        const PhotonTracer::PathSink sink = [&](const PhotonResult& pr) {
            // Visible: the Y of the path's RGB, or its scalar weight in grey.
            const double w = rgb ? luminance(pr.rgb) : pr.weight;
            if (pr.fate == Fate::absorbed) { t.absorbed += w; return; }
            const int j = pr.fate == Fate::escaped ? plan_.basis.exit_bin(pr.direction) : -1;
            if (j < 0) { t.lost += w; return; }
            const bool transmitted = (pr.direction.z > 0 ? 1 : -1) == trans_sign_;
            const std::size_t base = std::size_t(j) * slots.stride;
            double* bin = &t.bins[base];
            if (transmitted) {
                bin[slots.ty] += w;
                if (moments) bin[slots.rt0 + rep] += w;
                pt += w;
                if (within_ && pr.diffuse > 0) { ends.emplace_back(std::uint32_t(2 * j), w); w2t += w * w; }
                if (slots.tx >= 0) { bin[slots.tx] += cie_X(pr.rgb); bin[slots.tz] += cie_Z(pr.rgb); }
            } else {
                bin[slots.ry] += w;
                if (moments) bin[slots.rr0 + rep] += w;
                pr_ += w;
                if (within_ && pr.diffuse > 0) { ends.emplace_back(std::uint32_t(2 * j + 1), w); w2r += w * w; }
                if (slots.rx >= 0) { bin[slots.rx] += cie_X(pr.rgb); bin[slots.rz] += cie_Z(pr.rgb); }
            }
        };
        const Bounds& box = config_.box;
        for (std::uint64_t k = k0; k < k1; ++k) {
            Rng rng = Rng::for_item(config_.seed, run_id_, std::uint64_t(b_), k);
            rep = int(k % kReplicates);
            const Replicate& rp = rep_[rep];
            const std::uint64_t i = k / kReplicates;
            const Point2 a = r2_point(i, rp.pos);
            const double px = box.lo.x + a.x * plan_.width, py = box.lo.y + a.y * plan_.height;
            const Point2 u = direction_point(rp, perm_[rp.offset + (i - rp.i0)]);
            const Vec3 dir = plan_.basis.sender_direction(b_, u, side_);
            pt = pr_ = 0;
            ends.clear();
            w2t = w2r = 0;
            SplitPoints sp = rp.split;
            sp.index = split_perm_[rp.offset + (i - rp.i0)];
            tracer_.trace(Vec3{px, py, z_start_}, dir, rng, t.rays, sink, split_, sp);
            if (within_) {
                // Children as K samples of the photon's event: the variance of their
                // mean in bin j is (K/(K-1)) (sum w^2 - X_j^2 / K), summed over bins.
                std::sort(ends.begin(), ends.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
                double x2t = 0, x2r = 0;
                for (std::size_t e = 0; e < ends.size();) {
                    const std::uint32_t key = ends[e].first;
                    double x = 0;
                    for (; e < ends.size() && ends[e].first == key; ++e) x += ends[e].second;
                    ((key & 1) ? x2r : x2t) += x * x;
                }
                const double K = split_, f = K / (K - 1);
                t.within_t += std::max(0.0, f * (w2t - x2t / K));
                t.within_r += std::max(0.0, f * (w2r - x2r / K));
            }
            t.t += pt; t.t2 += pt * pt;
            t.r += pr_; t.r2 += pr_ * pr_;
            t.rep_t[rep] += pt;
            t.rep_r[rep] += pr_;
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
    int split_;
    bool within_;
    int b_ = 0;
    std::uint64_t first_ = 0, count_ = 0;
    struct Replicate {
        R2Shift pos;                   // the shift of the start points' R2 set
        Point2 lattice;                // the shift of this round's direction lattice
        std::uint64_t generator = 1;   // its generating vector (1, generator) / n
        SplitPoints split;
        std::uint64_t i0 = 0, n = 0, offset = 0;  // this round's points i0 .. i0+n, at perm_[offset ..]
    };
    Replicate rep_[kReplicates];
    std::vector<std::uint32_t> perm_, split_perm_;

    // Point q of replicate rp's direction lattice for this round: (q/n, q g/n mod
    // 1), shifted by rp.lattice and tent-transformed. Each point is uniform (the
    // shift is), the round's n points are a rank-1 lattice, and with the tent
    // transform a shifted lattice integrates a smooth function of the direction
    // within the cell with O(n^-2) error.
    static Point2 direction_point(const Replicate& rp, std::uint64_t q) {
        const double n = double(rp.n);
        double x = double(q) / n + rp.lattice.x, y = double(q * rp.generator % rp.n) / n + rp.lattice.y;
        if (x >= 1) x -= 1;
        if (y >= 1) y -= 1;
        return tent({x, y});
    }
};

// Coverage (issue 24): a cell's first splits should reach every exit bin. A bin
// pair of a tree that stays 0 on both sides makes Radiance's checkBSDF print
// -nan, and a tree's Lambertian part (libBSDF takes its minimum) 0; Radiance's
// rcontrib gets there with -ad 700 children at every first diffuse event. Here
// a cell's round-0 split count is raised until its expected first-split
// children number C: a probe of kProbe analog photons (on streams of their
// own, so the cell's photons are untouched) estimates the share of photons
// that reach a diffusing event, and K = C / (Ns share), between the configured
// count and a cap. Any K per cell is unbiased (each child carries 1/K); cells
// whose photons mostly pass (a blind's open directions) get many children, the
// rest keep the configured count.
//  - TensorTree3: C = 128 children per exit bin, K up to 8192. A rank-3 tree
//    has only N/2 incident cells, so this is cheap (-t3 5 -c 500: 0.4 s), and
//    checkBSDF tests both of its transmission blocks, whose zeros no reducer
//    may fill (a blocked direction is 0).
//  - TensorTree4: C = 64 per bin but at most 4 Ns, K up to 256: its reflection
//    zeros are filled by the reducers (zero_fill.h,
//    NoiseReduceConfig::fill_unreached) and checkBSDF does not test its one
//    transmission tree, so only the cells that few photons reach diffusely are
//    raised. Full coverage took 2.7x the time at -t4 6 -c 2000, 16 Ns 1.75x.
//  - Klems: off (checkBSDF skips matrix values below 1e-4).
constexpr int kProbe = 64;
constexpr double kCoverage3 = 128, kCoverage4 = 64;  // children per exit bin

int coverage_split(const PhotonTracer& tracer, const Plan& plan, const GenerateConfig& config, RunSide side, int b,
                   int base) {
    if (base <= 1 || !config.coverage || config.target_error > 0 || plan.basis.kind() == BasisKind::klems) return base;
    const bool rank3 = plan.basis.kind() == BasisKind::tree3;
    const std::uint64_t run_id = side == RunSide::backward ? 0 : 1;
    const double z = side == RunSide::backward ? config.box.hi.z + 1e-5 : config.box.lo.z - 1e-5;
    int hits = 0;
    for (int k = 0; k < kProbe; ++k) {
        Rng rng = Rng::for_item(config.seed, 0x500 + run_id, std::uint64_t(b), std::uint64_t(k));
        const double px = config.box.lo.x + rng.uniform() * plan.width;
        const double py = config.box.lo.y + rng.uniform() * plan.height;
        const double u = rng.uniform(), v = rng.uniform();
        const Vec3 dir = plan.basis.sender_direction(b, {u, v}, side);
        bool diffuse = false;
        std::uint64_t rays = 0;
        tracer.trace(Vec3{px, py, z}, dir, rng, rays, [&](const PhotonResult& r) { diffuse |= r.diffuse > 0; }, 0);
        hits += diffuse;
    }
    double children = (rank3 ? kCoverage3 : kCoverage4) * plan.n_out;
    if (!rank3) children = std::min(children, 4.0 * double(plan.ns));
    const double events = double(plan.ns) * std::max(0.5, double(hits)) / kProbe;
    const int cap = rank3 ? 8192 : 256;
    return int(std::clamp(std::ceil(children / events), double(base), double(std::max(base, cap))));
}

// The tallies a cell folds its batches in (kGroup batches and their sum), kept
// for the next cell: a tree's tally is n_out x stride doubles (2.4 MB a batch at
// -t4 7), and fresh ones per cell cost a page fault per 4 KiB touched, which at
// -t4 7 took more time than the tracing. Cells on any thread take and return
// them; a buffer's contents never carry over (BatchTally::init zeroes them).
class TallyPool {
public:
    struct Buffers {
        BatchTally sum;
        std::vector<BatchTally> group;
    };
    std::unique_ptr<Buffers> take() {
        std::lock_guard<std::mutex> lock(mutex_);
        if (free_.empty()) return std::make_unique<Buffers>();
        std::unique_ptr<Buffers> b = std::move(free_.back());
        free_.pop_back();
        return b;
    }
    void give(std::unique_ptr<Buffers> b) {
        std::lock_guard<std::mutex> lock(mutex_);
        free_.push_back(std::move(b));
    }

private:
    std::mutex mutex_;
    std::vector<std::unique_ptr<Buffers>> free_;
};

// Step 3, fold the batches: kGroup at a time, added in batch order, so that memory
// stays bounded for any -c and the sum does not depend on the thread count. The
// sum is left in buffers.sum.
void fold_batches(const CellTracer& cell, std::uint64_t nbatch, TallyPool::Buffers& buffers) {
    BatchTally& sum = buffers.sum;
    if (nbatch == 0) {
        sum = BatchTally{};
        return;
    }
    std::vector<BatchTally>& group = buffers.group;
    if (group.size() < std::size_t(std::min(kGroup, nbatch))) group.resize(std::size_t(std::min(kGroup, nbatch)));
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
}

// The variance of a mean from its replicates' sums: the spread of the replicate
// means (equal weights; their sizes differ by at most one photon). Replicates
// without photons (a round of fewer photons than replicates) are left out; 0
// when fewer than two remain.
double replicate_variance(const double* sums, const std::uint64_t* sizes) {
    double mu[kReplicates], mean = 0;
    int m2 = 0;
    for (int m = 0; m < kReplicates; ++m) {
        if (sizes[m] == 0) continue;
        mu[m2] = sums[m] / double(sizes[m]);
        mean += mu[m2++];
    }
    if (m2 < 2) return 0;
    mean /= m2;
    double ss = 0;
    for (int m = 0; m < m2; ++m) ss += (mu[m] - mean) * (mu[m] - mean);
    return ss / (double(m2) * double(m2 - 1));
}

// Step 4, merge a cell's new sums (`count` photons from photon `first`) into its
// means per bin (flux fractions), their variances and the cell's energy account.
// A round's variance comes from its replicates; rounds are independent, so the
// variance of the cell's mean over all n photons is sum_r n_r^2 V_r / n^2. A
// cell's first sums are converted directly; later rounds recover the previous
// sums from the means (float bins, double account) and divide again.
void merge_cell(const BatchTally& sum, int b, std::uint64_t first, std::uint64_t count, const Plan& plan,
                RunTally& run) {
    const Slots& slots = plan.slots;
    CellTally& c = run.cells[b];
    const std::uint64_t n0 = c.photons, n = n0 + count;
    const double inv = 1.0 / double(n), old = double(n0);
    std::uint64_t sizes[kReplicates];
    for (int m = 0; m < kReplicates; ++m) {
        const auto M = std::uint64_t(kReplicates), um = std::uint64_t(m);
        sizes[m] = (first + count + (M - 1 - um)) / M - (first + (M - 1 - um)) / M;
    }
    const double r2 = double(count) * double(count), o2 = old * old, inv2 = inv * inv;  // n_r^2, n0^2, 1/n^2
    for (int j = 0; j < plan.n_out; ++j) {
        const double* bin = &sum.bins[std::size_t(j) * slots.stride];
        const std::size_t i = run.index(b, j);
        double sy_t = bin[slots.ty], sy_r = bin[slots.ry];
        if (n0 > 0) {
            sy_t += old * run.trans[i];
            sy_r += old * run.refl[i];
        }
        run.trans[i] = float(sy_t * inv);
        run.refl[i] = float(sy_r * inv);
        if (slots.tx >= 0) {
            const double p = n0 > 0 ? old : 0;
            run.trans_x[i] = float((bin[slots.tx] + p * run.trans_x[i]) * inv);
            run.trans_z[i] = float((bin[slots.tz] + p * run.trans_z[i]) * inv);
            run.refl_x[i] = float((bin[slots.rx] + p * run.refl_x[i]) * inv);
            run.refl_z[i] = float((bin[slots.rz] + p * run.refl_z[i]) * inv);
        }
        if (slots.rt0 >= 0) {
            const double vt = replicate_variance(bin + slots.rt0, sizes), vr = replicate_variance(bin + slots.rr0, sizes);
            const double pt = n0 > 0 ? o2 * run.trans_var[i] : 0, pr = n0 > 0 ? o2 * run.refl_var[i] : 0;
            run.trans_var[i] = float((pt + r2 * vt) * inv2);
            run.refl_var[i] = float((pr + r2 * vr) * inv2);
        }
    }
    c.dh_t_rep += r2 * replicate_variance(sum.rep_t, sizes);
    c.dh_r_rep += r2 * replicate_variance(sum.rep_r, sizes);

    double st = sum.t, sr = sum.r, sa = sum.absorbed, sl = sum.lost;
    if (n0 > 0) {
        const EnergyAccount& a = c.account;
        st += old * a.transmitted;
        sr += old * a.reflected;
        sa += old * a.absorbed;
        sl += old * a.lost;
    }
    c.account = {st * inv, sr * inv, sa * inv, sl * inv};
    c.t2 = (old * c.t2 + sum.t2) * inv;
    c.r2 = (old * c.r2 + sum.r2) * inv;
    c.photons = n;
}

// Per-photon variance of the mean of a cell's T (or R) account.
double account_variance(double mean, double mean_sq, std::uint64_t n) {
    return n > 1 ? std::max(0.0, mean_sq - mean * mean) / double(n - 1) : 0.0;
}

// Step 4b, the cells' dh errors: per-photon variances scaled by the run's ratio of
// the replicates' variance to the per-photon one (after every round; idempotent).
void calibrate_errors(RunTally& run) {
    for (int k = 0; k < 2; ++k) {
        const bool t = k == 0;
        double rep = 0, pp = 0;
        for (const CellTally& c : run.cells) {
            if (c.photons == 0) continue;
            const double n = double(c.photons);
            rep += (t ? c.dh_t_rep : c.dh_r_rep) / (n * n);
            pp += account_variance(t ? c.account.transmitted : c.account.reflected, t ? c.t2 : c.r2, c.photons);
        }
        const double scale = rep > 0 && pp > 0 ? rep / pp : 1.0;
        for (CellTally& c : run.cells) {
            const double v =
                scale * account_variance(t ? c.account.transmitted : c.account.reflected, t ? c.t2 : c.r2, c.photons);
            (t ? c.transmitted_error : c.reflected_error) = std::sqrt(v);
        }
    }
}

// Step 5 (target runs), the next round: photons per cell of every run, or all zero
// when the estimates meet the target or the cap leaves nothing.
//
// Cell b of run r has, per block k of its run, the variance of its current mean
// cv_kb (BlockError::cell_var) over n_b photons, and its future photons a
// per-photon variance s_kb and a cost c_b (Future). With n'_b photons the block's
// numerator becomes sum_b (n_b^2 cv_kb + (n'_b - n_b) s_kb) / n'_b^2. The counts
// are n'_b = max(n_b, lambda a_b), a_b = sqrt(sum_k s_kb / (t^2 sum_f2_k) / c_b)
// (Neyman allocation with costs, across all cells of all runs), lambda the least
// value for which every block's predicted estimate is at most kSafety t. A round at
// most multiplies the photons by kGrowth (the estimates of a small first round
// are noisy), and never passes the cap.
constexpr double kGrowth = 8;
// The planned estimate's margin below the target: the last round's estimate
// lands within about 0.5 % of its plan on the grey blinds (0.0148 for 0.01478),
// and a miss costs a small extra round. 0.97 spent 3 % more photons.
constexpr double kSafety = 0.985;

// Forgets a cell's tallies (its means, variances and account), as if it had not
// been traced.
void reset_cell(RunTally& run, int b) {
    for (std::vector<float>* a : {&run.trans, &run.refl, &run.trans_x, &run.trans_z, &run.refl_x, &run.refl_z,
                                  &run.trans_var, &run.refl_var})
        if (!a->empty()) std::fill(a->begin() + std::ptrdiff_t(run.index(b, 0)), a->begin() + std::ptrdiff_t(run.index(b + 1, 0)), 0.0f);
    run.cells[b] = CellTally{};
}

// A cell's future photons: cost (ray queries) and per-photon variance of its
// run's transmission [0] and reflection [1] blocks.
struct Future {
    double cost = 1;
    double var[2] = {0, 0};
    bool traced = false;  // a cell of this run (GenerateConfig::only_cells)
};

std::vector<std::vector<std::uint64_t>> next_round(const std::vector<BlockError>& errors,
                                                   const std::vector<RunTally>& runs,
                                                   const std::vector<std::vector<Future>>& future, double target,
                                                   std::uint64_t done, std::uint64_t cap) {
    std::vector<std::vector<std::uint64_t>> add(runs.size());
    std::vector<std::vector<double>> share(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
        add[r].assign(runs[r].cells.size(), 0);
        share[r].assign(runs[r].cells.size(), 0.0);
    }
    auto run_of = [&](const BlockError& e) {
        for (std::size_t r = 0; r < runs.size(); ++r)
            if (runs[r].side == e.side) return r;
        return runs.size();
    };
    // The blocks' multipliers (KKT of: least cost with every block within the
    // target): a block well below the target must not draw photons, so each
    // starts at 1 / (t^2 sum_f2) and is scaled by (its predicted ratio / kSafety)^2
    // after each solve, which leaves the binding blocks and fades the others.
    std::vector<double> mu(errors.size(), 0.0);
    for (std::size_t k = 0; k < errors.size(); ++k)
        if (errors[k].sum_f2 > 0) mu[k] = 1 / (target * target * errors[k].sum_f2);
    auto set_shares = [&] {
        for (auto& v : share) std::fill(v.begin(), v.end(), 0.0);
        for (std::size_t k = 0; k < errors.size(); ++k) {
            const BlockError& e = errors[k];
            const std::size_t r = run_of(e);
            if (r == runs.size() || !(mu[k] > 0)) continue;
            for (std::size_t b = 0; b < share[r].size(); ++b)
                share[r][b] += mu[k] * future[r][b].var[e.transmission ? 0 : 1];
        }
        for (std::size_t r = 0; r < runs.size(); ++r)
            for (std::size_t b = 0; b < share[r].size(); ++b)
                share[r][b] = std::sqrt(share[r][b] / future[r][b].cost);
    };
    auto counts = [&](double lambda, std::size_t r, std::size_t b) {
        const double n = double(runs[r].cells[b].photons);
        return std::max(n, std::ceil(lambda * share[r][b]));
    };
    auto ratio = [&](double lambda, const BlockError& e) {
        const std::size_t r = run_of(e);
        if (r == runs.size() || !(e.sum_f2 > 0)) return 0.0;
        double num = 0;
        for (std::size_t b = 0; b < e.cell_var.size() && b < share[r].size(); ++b) {
            if (!future[r][b].traced) continue;
            const double n = double(runs[r].cells[b].photons), m = counts(lambda, r, b);
            const double sv = future[r][b].var[e.transmission ? 0 : 1];
            if (m == 0) {  // a cell started afresh and given nothing: unknown
                if (sv > 0) return 1e30;
                continue;
            }
            num += (n * n * (n > 0 ? e.cell_var[b] : 0.0) + (m - n) * sv) / (m * m);
        }
        return std::sqrt(num / e.sum_f2) / target;
    };
    auto worst = [&](double lambda) {
        double w = 0;
        for (const BlockError& e : errors) w = std::max(w, ratio(lambda, e));
        return w;
    };
    auto total = [&](double lambda) {
        double t = 0;
        for (std::size_t r = 0; r < runs.size(); ++r)
            for (std::size_t b = 0; b < share[r].size(); ++b) t += counts(lambda, r, b);
        return t;
    };
    auto solve = [&] {  // the least lambda that meets every block
        double hi = 1;
        while (worst(hi) > kSafety && hi < 1e30) hi *= 2;
        double lo = 0;
        for (int it = 0; it < 100; ++it) {
            const double mid = (lo + hi) / 2;
            (worst(mid) > kSafety ? lo : hi) = mid;
        }
        return hi;
    };
    double lambda = 0;
    for (int it = 0; it < 8; ++it) {
        set_shares();
        lambda = solve();
        for (std::size_t k = 0; k < errors.size(); ++k) {
            const double q = ratio(lambda, errors[k]) / kSafety;
            mu[k] *= q * q;
        }
    }
    // Growth and cap: the largest lambda whose total stays within both.
    const double limit = std::min(kGrowth * double(done), cap > 0 ? double(done) + double(cap) : 1e300);
    if (total(lambda) > limit) {
        double a = 0, z = lambda;
        for (int it = 0; it < 100; ++it) {
            const double mid = (a + z) / 2;
            (total(mid) > limit ? z : a) = mid;
        }
        lambda = a;
    }
    for (std::size_t r = 0; r < runs.size(); ++r)
        for (std::size_t b = 0; b < share[r].size(); ++b) {
            if (!future[r][b].traced) continue;  // not traced (only_cells)
            // At most 10^9 photons per cell and round (the permutation is 32-bit);
            // whole multiples of the replicates (rounded down: the cap holds), so
            // that each gets its share.
            std::uint64_t a = std::uint64_t(counts(lambda, r, b)) - runs[r].cells[b].photons;
            a = a / kReplicates * kReplicates;
            add[r][b] = std::min<std::uint64_t>(a, 1000000000);
        }
    return add;
}

// Step 6 (target runs, after round 0), each cell's split count for the rounds to
// come. A photon's per-photon variance in a block is its children's share W (the
// variance among a photon's own children, BatchTally::within_t) plus the rest B,
// which more children do not lower: with K' children instead of K it is B + W K/K'.
// Its cost in ray queries is 2 + (rays - 2) K'/K (a photon's own ray and overhead,
// then about one ray per child). The count of the ladder that minimises
// sum_k (variance / (t^2 sum_f2_k)) x cost over the blocks above the target, the
// cost of the cell's share of the target under Neyman allocation, is chosen; the
// Future it gives feeds next_round.
constexpr int kSplitLadder[] = {4, 8, 16, 32, 64, 128, 256};

struct RoundZero {  // a cell's round-0 figures
    double within[2] = {0, 0};  // sums over photons of the children's variance, T and R
    std::uint64_t rays = 0;
};

void choose_splits(const std::vector<BlockError>& errors, const std::vector<RunTally>& runs,
                   const std::vector<std::vector<RoundZero>>& zero, int base, double target,
                   std::vector<std::vector<int>>& split, std::vector<std::vector<Future>>& future) {
    for (std::size_t r = 0; r < runs.size(); ++r)
        for (std::size_t b = 0; b < runs[r].cells.size(); ++b) {
            const CellTally& c = runs[r].cells[b];
            if (c.photons == 0) continue;
            const double n = double(c.photons);
            const double rays = double(zero[r][b].rays) / n;
            // Per block of this run: its weight, the per-photon variance and its
            // children's share (the share measured on the full grid).
            double weight[2] = {0, 0}, var[2] = {0, 0}, share[2] = {0, 0};
            for (const BlockError& e : errors) {
                if (e.side != runs[r].side || !(e.sum_f2 > 0) || b >= e.cell_var.size()) continue;
                const int k = e.transmission ? 0 : 1;
                // Only the blocks above the target will draw photons (next_round).
                weight[k] = e.leaf_f_rms > target ? 1 / (target * target * e.sum_f2) : 0.0;
                var[k] = e.cell_var[b] * n;
                const double grid = cell_variance(runs[r], int(b), e.transmission) * n;  // per photon, all bins
                share[k] = grid > 0 ? std::clamp(zero[r][b].within[k] / n / grid, 0.0, 1.0) : 0.0;
            }
            // The cell's round-0 count: the configured one, or the coverage count
            // (coverage_split), which also stays the least it may take.
            const int k0 = split[r][b];
            double best = -1;
            int chosen = k0;
            for (int K : kSplitLadder) {
                if (k0 > base && K < k0) continue;
                const double f = double(k0) / K;
                double v = 0;
                for (int k = 0; k < 2; ++k) v += weight[k] * var[k] * ((1 - share[k]) + share[k] * f);
                const double cost = 2 + std::max(0.0, rays - 2) / f;
                if (best < 0 || v * cost < best) { best = v * cost; chosen = K; }
            }
            split[r][b] = chosen;
            const double f = double(k0) / chosen;
            Future& fu = future[r][b];
            fu.cost = 2 + std::max(0.0, rays - 2) / f;
            for (int k = 0; k < 2; ++k) fu.var[k] = var[k] * ((1 - share[k]) + share[k] * f);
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
    res.diffuse = scene_is_diffuse(scene);
    res.threads = plan.threads;
    res.target.target = config.target_error;

    EmbreeDevice device;
    EmbreeScene rt(device, scene, config.embree_mode);
    const PhotonTracer tracer(scene, rt, config.box, plan.trace);

    std::vector<char> wanted(plan.n_in, config.only_cells.empty() ? 1 : 0);
    for (int b : config.only_cells)
        if (b >= 0 && b < plan.n_in) wanted[b] = 1;

    tbb::task_arena arena(plan.threads);
    TallyPool pool;  // fold_batches' buffers, reused from cell to cell
    std::vector<std::vector<std::uint64_t>> add;  // photons per cell of this round, per run
    // Target runs: each cell's split count and future photons (choose_splits, after
    // round 0; the split of the configuration until then), and round 0's figures.
    const bool target = config.target_error > 0;
    const int base = plan.trace.split;
    const bool adapt = target && config.adapt_split && base > 1;
    std::vector<std::vector<int>> split;
    std::vector<std::vector<Future>> future;
    std::vector<std::vector<RoundZero>> zero;
    // The next photon index of every cell (its sequences and streams continue
    // there; CellTally::photons counts only the photons its means hold).
    std::vector<std::vector<std::uint64_t>> next_index;
    // Ray queries of the photons a cell's means hold (the cost of its next ones).
    std::vector<std::vector<std::uint64_t>> rays_held;
    for (RunSide side : {RunSide::backward, RunSide::forward}) {
        if (side == RunSide::backward ? !config.backward : !config.forward) continue;
        res.runs.push_back(empty_run(side, plan, config));
        add.emplace_back(plan.n_in, 0);
        for (int b = 0; b < plan.n_in; ++b) add.back()[b] = wanted[b] ? plan.ns : 0;
        split.emplace_back(plan.n_in, base);
        future.emplace_back(plan.n_in);
        zero.emplace_back(plan.n_in);
        next_index.emplace_back(plan.n_in, 0);
        rays_held.emplace_back(plan.n_in, 0);
    }
    for (int round = 0;; ++round) {
        for (std::size_t r = 0; r < res.runs.size(); ++r) {
            RunTally& run = res.runs[r];
            const RunSide side = run.side;
            const std::vector<std::uint64_t>& n = add[r];
            std::vector<std::uint64_t> cell_rays(plan.n_in, 0);
            arena.execute([&] {
                tbb::parallel_for(0, plan.n_in, [&](int b) {
                    if (n[b] == 0) return;
                    if (round == 0 && config.store && config.store->restore(side, b, run, cell_rays[b])) {
                        if (config.progress) config.progress->fetch_add(n[b], std::memory_order_relaxed);
                        return;
                    }
                    if (round == 0) split[r][b] = coverage_split(tracer, plan, config, side, b, base);
                    CellTracer cell(plan, config, tracer, side, split[r][b], adapt && round == 0);
                    cell.start_cell(b, next_index[r][b], n[b], round);
                    std::unique_ptr<TallyPool::Buffers> buffers = pool.take();
                    fold_batches(cell, (n[b] + kBatch - 1) / kBatch, *buffers);
                    const BatchTally& sum = buffers->sum;
                    cell_rays[b] = sum.rays;
                    if (round == 0) zero[r][b] = {{sum.within_t, sum.within_r}, sum.rays};
                    rays_held[r][b] += sum.rays;
                    merge_cell(sum, b, next_index[r][b], n[b], plan, run);
                    next_index[r][b] += n[b];
                    if (round == 0 && config.store) config.store->save(side, b, run, cell_rays[b]);
                    pool.give(std::move(buffers));
                });
            });
            device.check("tracing");
            calibrate_errors(run);
            for (int b = 0; b < plan.n_in; ++b) res.photons += n[b];
            for (std::uint64_t x : cell_rays) res.rays += x;
        }
        res.target.rounds = round + 1;
        if (!target) break;

        res.errors = config.block_errors ? config.block_errors(res) : grid_block_errors(res);
        double worst = 0;
        for (const BlockError& e : res.errors) worst = std::max(worst, e.leaf_f_rms);
        res.target.worst = worst;
        res.target.met = worst <= config.target_error;
        std::uint64_t next = 0;
        if (!res.target.met && round + 1 < config.max_rounds) {
            const std::uint64_t left = config.max_photons > res.photons ? config.max_photons - res.photons : 0;
            // A cap that leaves less than one photon per cell, or 1% of the run, has stopped it.
            const std::uint64_t cells = std::uint64_t(plan.n_in) * res.runs.size();
            if (config.max_photons > 0 && (left < cells || left < res.photons / 100)) {
                res.target.capped = true;
            } else {
                // Future photons are like the ones a cell holds (measured: their
                // variance and rays), until a split count is chosen after round 0.
                for (std::size_t r = 0; r < res.runs.size(); ++r)
                    for (int b = 0; b < plan.n_in; ++b) {
                        const CellTally& c = res.runs[r].cells[b];
                        future[r][b].cost = c.photons ? double(rays_held[r][b]) / double(c.photons) : 1;
                        future[r][b].traced = wanted[b] != 0;
                        future[r][b].var[0] = future[r][b].var[1] = 0;
                    }
                for (const BlockError& e : res.errors)
                    for (std::size_t r = 0; r < res.runs.size(); ++r)
                        if (res.runs[r].side == e.side)
                            for (int b = 0; b < plan.n_in && std::size_t(b) < e.cell_var.size(); ++b)
                                future[r][b].var[e.transmission ? 0 : 1] =
                                    e.cell_var[b] * double(res.runs[r].cells[b].photons);
                // A cell whose split count changes starts afresh: its round-0 photons
                // were a pilot (at the old count their variance would weigh on the
                // mean), counted in the photons traced but not in its means; its
                // next round is a first round at the new count (its Neyman share,
                // at least Ns/4 photons: fewer leave its transmission too noisy to
                // plan with; at most Ns), whose measured variance plans the rounds
                // after it.
                std::vector<std::vector<char>> fresh(res.runs.size(), std::vector<char>(plan.n_in, 0));
                if (round == 0 && adapt && (config.max_photons == 0 || left >= 4 * res.photons)) {
                    const std::vector<std::vector<int>> split0 = split;
                    choose_splits(res.errors, res.runs, zero, base, config.target_error, split, future);
                    for (std::size_t r = 0; r < res.runs.size(); ++r)
                        for (int b = 0; b < plan.n_in; ++b)
                            if (split[r][b] != split0[r][b] && res.runs[r].cells[b].photons > 0) {
                                reset_cell(res.runs[r], b);
                                rays_held[r][b] = 0;
                                fresh[r][b] = 1;
                            }
                }
                add = next_round(res.errors, res.runs, future, config.target_error, res.photons,
                                 config.max_photons > 0 ? left : 0);
                // After the round at the chosen split counts, plan half of what its
                // measured variance asks for: the first splits' children are one
                // low-discrepancy set per round (SplitPoints), so a larger round's
                // photons carry less variance each than the measured ones, and the
                // full plan overshoots (glossy blinds: 1.08 % for a 1.5 % target,
                // 6.1 s; planned by halves 1.43 %, 4.0 s).
                if (round >= 1)
                    for (auto& v : add)
                        for (std::uint64_t& x : v)
                            if (x > 0) x = whole_replicates(x / 2);
                for (std::size_t r = 0; r < res.runs.size(); ++r)
                    for (int b = 0; b < plan.n_in; ++b)
                        if (fresh[r][b]) add[r][b] = whole_replicates(std::clamp<std::uint64_t>(add[r][b], plan.ns / 4, plan.ns));
                for (const auto& v : add)
                    for (std::uint64_t x : v) next += x;
                res.target.capped = config.max_photons > 0 && res.photons + next + cells >= config.max_photons;
            }
        }
        if (config.on_round) config.on_round({round, res.photons, worst, next});
        if (next == 0) break;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return res;
}

}  // namespace bsdf
