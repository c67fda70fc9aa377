// generate()'s steps 2 to 4 (cell_tracer.h).
#include "cell_tracer.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include <tbb/parallel_for.h>

namespace bsdf::detail {

namespace {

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

}  // namespace

void CellTracer::start_cell(int b, std::uint64_t first, std::uint64_t count, int round) {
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

void CellTracer::trace_batch(std::uint64_t bi, BatchTally& t) const {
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

Point2 CellTracer::direction_point(const Replicate& rp, std::uint64_t q) {
    const double n = double(rp.n);
    double x = double(q) / n + rp.lattice.x, y = double(q * rp.generator % rp.n) / n + rp.lattice.y;
    if (x >= 1) x -= 1;
    if (y >= 1) y -= 1;
    return tent({x, y});
}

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
//  - TensorTree3: C = 128 children per exit bin, but at most the larger of
//    16 Ns and 2^17, K up to 8192. A rank-3 tree has only N/2 incident cells,
//    and checkBSDF tests both of its transmission blocks, whose zeros no
//    reducer may fill (a blocked direction is 0). Uncapped, -t3 7 -c 4000 took
//    13.2 s for 0.56 s (64 Ns: 2.1 s).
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
    children = std::min(children, rank3 ? std::max(16.0 * double(plan.ns), 131072.0) : 4.0 * double(plan.ns));
    const double events = double(plan.ns) * std::max(0.5, double(hits)) / kProbe;
    const int cap = rank3 ? 8192 : 256;
    return int(std::clamp(std::ceil(children / events), double(base), double(std::max(base, cap))));
}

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

namespace {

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

}  // namespace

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

}  // namespace bsdf::detail
