// Steps 2 to 4 of generate() (generator.cpp): the plan it traces, one incident
// cell's photons in fixed batches (CellTracer), its round-0 split count
// (coverage_split), the batches folded into one tally (TallyPool, fold_batches)
// and merged into the cell's means (merge_cell). Internal to src/generate/.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <libgen/generate/generator.h>

namespace bsdf::detail {

// Photons per batch: the unit of parallel work inside one incident cell. Fixed, so
// the summation order does not depend on the thread count.
constexpr std::uint64_t kBatch = 2048;
// Batches in flight per incident cell (their tallies are held until added).
constexpr std::uint64_t kGroup = 16;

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
inline Point2 r2_point(std::uint64_t k, R2Shift s) {
    return {u64_to_unit(k * kR2Step1 + s.x), u64_to_unit(k * kR2Step2 + s.y)};
}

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
    void start_cell(int b, std::uint64_t first, std::uint64_t count, int round);

    // Photons first + [bi*kBatch, (bi+1)*kBatch) of the cell into `t`. Every end
    // of a photon's path tree lands in the sink, and in its replicate's sums; the
    // photon's own T and R (sums over its children) feed the cells' dh errors.
    void trace_batch(std::uint64_t bi, BatchTally& t) const;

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
    static Point2 direction_point(const Replicate& rp, std::uint64_t q);
};

// A cell's round-0 split count (the coverage of its first splits).
int coverage_split(const PhotonTracer& tracer, const Plan& plan, const GenerateConfig& config, RunSide side, int b,
                   int base);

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

// Step 3 (cell_tracer.cpp).
void fold_batches(const CellTracer& cell, std::uint64_t nbatch, TallyPool::Buffers& buffers);

// Step 4 (cell_tracer.cpp).
void merge_cell(const BatchTally& sum, int b, std::uint64_t first, std::uint64_t count, const Plan& plan,
                RunTally& run);

}  // namespace bsdf::detail
