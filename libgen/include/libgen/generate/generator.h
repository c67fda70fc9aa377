// The photon sampler: GenerateConfig -> flux tallies for every requested run
// (spec/genbsdf.md §4-9, §15).
//
// For each incident cell (incident.h) Ns = nx*ny photons (the count of §4) enter
// through the aperture rectangle. Photon k starts at point k of a randomly shifted
// R2 low-discrepancy sequence over the aperture, and its direction parameter is
// point pi(k) of a second shifted R2 set over the cell, pi a random permutation per
// cell: positions and directions are each evenly spread (also modulo a slat pitch,
// which a jittered nx x ny grid is not), their pairing is random, and every photon
// is uniformly distributed, so the estimate is unbiased (§5.3 allows any such
// scheme). Backward photons start at z = z1 + 1e-5, forward ones at z0 - 1e-5 (§5.1).
//
// Colour: a grey scene (every Material::is_grey) is traced with a scalar luminance
// weight; otherwise every path carries RGB, and each bin's Visible value is the Y of
// its RGB sum (CIE X and Z, with +C, from the same sum).
//
// Determinism: photon k of cell b in run r draws from Rng::for_item(seed, r, b, k);
// each cell is split into fixed batches whose tallies are summed in batch order.
// The result does not depend on the thread count or on scheduling.
#pragma once

#include <atomic>
#include <cstdint>

#include <libgen/trace/photon_tracer.h>
#include <libgen/generate/tallies.h>

namespace bsdf {

class Scene;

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
    bool bin_variance = false;      // also tally the variance of every bin
    // Incident cells to trace (empty: all); others stay zero. For tests and probes.
    std::vector<int> only_cells;
    // Photons finished so far, updated as batches complete (progress display);
    // a restored cell counts all its photons at once.
    std::atomic<std::uint64_t>* progress = nullptr;
    // Checkpoint: cells found here are not traced again, cells traced are saved.
    CellStore* store = nullptr;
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
