// The photon sampler: GenerateConfig -> flux tallies for every requested run
// (spec/genbsdf.md §4-9, §15).
//
// For each incident cell (incident.h) Ns = nx*ny photons (the count of §4) enter
// through the aperture rectangle. Photon k, point i = k / 8 of replicate k mod 8
// (below), starts at point i of a randomly shifted R2 low-discrepancy sequence
// over the aperture, and its direction parameter is point pi(i) of the round's
// rank-1 lattice over the cell (randomly shifted, tent-transformed: O(n^-2) for
// a smooth integrand), pi a random permutation: positions and directions are each
// evenly spread (positions also modulo a slat pitch, which a jittered nx x ny grid
// is not), their pairing is random, and every photon is uniformly distributed, so
// the estimate is unbiased (§5.3 allows any such scheme). A photon's first split
// takes its children from the replicate's point set of the round (SplitPoints,
// photon_tracer.h). Backward photons start at z = z1 + 1e-5, forward ones at z0 - 1e-5 (§5.1).
//
// Colour: a grey scene (every Material::is_grey) is traced with a scalar luminance
// weight; otherwise every path carries RGB, and each bin's Visible value is the Y of
// its RGB sum (CIE X and Z, with +C, from the same sum).
//
// Determinism: photon k of cell b in run r draws from Rng::for_item(seed, r, b, k);
// each cell is split into fixed batches whose tallies are summed in batch order.
// The result does not depend on the thread count or on scheduling.
//
// Error estimates: photon k of a cell belongs to replicate k mod 8, each replicate
// with independently shifted point sets and its own pairing, so the spread
// of the 8 replicate means gives every bin's variance and every cell's dh
// variance without counting the points' stratification as noise (per-photon
// moments would, by 1.7x in F_rms for a blind's direct transmission). The cells'
// dh errors are per-photon errors scaled by the run's replicate/per-photon ratio
// (stable per cell). No seed is fixed for it and nothing is smoothed.
//
// Rounds (target_error > 0): round 0 traces Ns photons per cell as above; then
// the block estimates (block_errors) decide whether every block is at or below
// the target, and if not, the next round gives each incident cell more photons
// in proportion to the error it contributes (Neyman allocation with costs, n_b ~
// sqrt(sum over the binding blocks of its per-photon variance / (target^2 sum
// F^2) / its rays per photon)), with the total set so that every block's
// predicted error meets 0.985 x target (after the round at the chosen split
// counts, half of that plan: see generate()). Round r of cell b continues the
// cell's start points: photons [n_b, n_b + m) take each replicate's next points
// of its shifted R2 set, paired by a fresh permutation with the round's own
// direction lattice and split points, and their own per-photon streams; the new sums are merged into the
// cell's means (and a round's variance, from its replicates, into the bins'). Everything a round decides comes from the
// tallies in a fixed order, so the output is the same for any thread count.
//
// Split counts (adapt_split, target runs): after round 0 each cell's split count
// is chosen (4 .. 256) from the share of its photons' variance that lies among a
// photon's own children (more children lower it) against their cost in rays; a
// cell whose count changes drops its round-0 photons (a pilot, counted in the
// photons traced) and takes its Neyman share, within [Ns/4, Ns], at the new
// count, whose measured variance and cost plan the later rounds (Neyman allocation with costs). Photon indices
// continue, so no stream is used twice.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>

#include <libgen/trace/embree_scene.h>
#include <libgen/trace/photon_tracer.h>
#include <libgen/generate/tallies.h>

namespace bsdf {

class Scene;
class RankLink;

// Where finished incident cells are kept across runs (checkpoint.h). generate()
// asks for each cell before tracing it and hands over each cell it traced; both
// are called from worker threads, for different cells.
class CellStore {
public:
    virtual ~CellStore() = default;
    // Fills cell `cell` of `run` (its bins in every array and run.cells[cell]) and
    // its ray count from the store; false when the cell is not stored.
    virtual bool restore(RunSide side, int cell, RunTally& run, std::uint64_t& rays) = 0;
    virtual void save(RunSide side, int cell, const RunTally& run, std::uint64_t rays) = 0;
};

struct GenerateConfig {
    BasisKind basis = BasisKind::klems;
    KlemsKind klems = KlemsKind::Full;
    int log2_res = 4;               // -t3/-t4 g
    bool backward = true;           // +b
    bool forward = false;           // +f
    std::uint64_t samples = 2000;   // -c Nsamp (adjusted to nx*ny, §4)
    Bounds box;                     // x0..x1, y0..y1, z0..z1 (§2)
    // trace.colour forces RGB transport; generate() also turns it on for +C and for
    // any scene with a coloured material (genbsdf.md §7, §9: Visible is the Y of the
    // RGB tally, never the product of per-event luminances).
    TraceConfig trace;
    bool chroma = false;            // +C: also tally CIE X and Z (chroma blocks)
    std::uint64_t seed = 1;
    int threads = 0;                // 0: all cores
    bool bin_variance = true;       // also tally the variance of every bin (error estimates)
    // --target-error: sample in rounds until every block's estimate (block_errors)
    // is at most this fraction; 0: one round of `samples` photons per cell.
    double target_error = 0;
    std::uint64_t max_photons = 0;  // cap on all photons of a target run (0: none)
    int max_rounds = 16;            // rounds of a target run at most
    // Target runs: after round 0 choose each incident cell's split count (4 .. 256)
    // from its children's share of the variance and its cost (generator.cpp,
    // choose_splits); false keeps trace.split.
    bool adapt_split = true;
    // The estimates a target run tests (genbsdf: the blocks it writes, trees at
    // their leaves); empty: grid_block_errors (error_estimate.h) of every block.
    std::function<std::vector<BlockError>(const GenerateResult&)> block_errors;
    // Called after each round of a target run, from the calling thread.
    struct RoundReport {
        int round = 0;
        std::uint64_t photons = 0;       // photons traced so far
        double worst = 0;                // largest block estimate
        std::uint64_t next_photons = 0;  // photons the next round will trace (0: done)
    };
    std::function<void(const RoundReport&)> on_round;
    // Tree runs without a target: raise each incident cell's split count until
    // its first splits reach every exit bin (generator.cpp, coverage_split).
    // Ignored for Klems and --target-error runs; genbsdf sets it.
    bool coverage = false;
    // Incident cells to trace (empty: all); others stay zero. For tests and probes.
    std::vector<int> only_cells;
    // Embree's mode (embree_scene.h): automatic picks the fast mode where its
    // estimated edge leak is at most 1e-5 of the hits. Tests that check bins
    // which must be exactly 0 ask for robust (watertight) tracing.
    EmbreeMode embree_mode = EmbreeMode::automatic;
    // Photons finished so far, updated as batches complete (progress display);
    // a restored cell counts all its photons at once.
    std::atomic<std::uint64_t>* progress = nullptr;
    // Set from another thread to stop: cells not yet started are skipped and
    // generate() throws Cancelled (error.h) after the cells in flight.
    const std::atomic<bool>* cancel = nullptr;
    // Checkpoint: cells found here are not traced again, cells traced are saved.
    CellStore* store = nullptr;
    // One run over many processes (ranks.h, issue 22): rank 0 plans, dispatches
    // and returns the result; the other ranks trace what it sends and return a
    // result without runs. The output is the same bytes for any number of ranks
    // and threads. Checkpoints and progress are rank 0's.
    RankLink* ranks = nullptr;
};

// Sample counts of §4: nx = int(sqrt(N*w/h) + 1), ny = int(N/nx + 1).
void aperture_strata(std::uint64_t samples, double width, double height, std::uint64_t& nx, std::uint64_t& ny);

IncidentBasis make_basis(const GenerateConfig& config);

// Float arrays per run the tallies of this configuration hold (Y of T and R,
// CIE X and Z with chroma, variances with bin_variance).
int tally_arrays(const GenerateConfig& config);

// Bytes the tallies of this configuration need (checked against memory before
// anything is allocated). Throws UsageError for a tree resolution outside 1..12.
std::uint64_t tally_bytes(const GenerateConfig& config);

// Throws UsageError for an impossible configuration (no run, an empty aperture,
// tallies too large for this machine's memory) before allocating anything.
GenerateResult generate(const Scene& scene, const GenerateConfig& config);

}  // namespace bsdf
