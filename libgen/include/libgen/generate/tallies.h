// What the photon sampler hands on: flux fractions per (incident cell, exiting bin)
// for each run, the energy account of every incident cell, and the sample counts
// (spec/genbsdf.md §4, §7, §15).
//
// F(b -> j) is the mean over the Ns photons of incident cell b of the luminance
// (CIE Y) they carry out into exiting bin j; index b*n_out + j (incident cell
// slowest), the order of the full-resolution grids (rttree-reduce.md §3). A
// backward run's transmission is what leaves toward -Z ("behind"), its reflection
// what leaves toward +Z ("face"); the forward run the other way round (§5.2).
//
// This header deliberately holds no geometry: the packaging code that turns it into
// a BSDF document needs only libreduce.
#pragma once

#include <cmath>

#include <cstdint>
#include <string>
#include <vector>

#include <libgen/trace/incident.h>

namespace bsdf {

// Fate of the light of one incident cell, as fractions of the entering flux; the
// four sum to 1 (exactly for analog materials, in expectation otherwise).
struct EnergyAccount {
    double transmitted = 0, reflected = 0, absorbed = 0, lost = 0;
    double sum() const { return transmitted + reflected + absorbed + lost; }
};

struct CellTally {
    EnergyAccount account;
    // Standard errors of account.transmitted and account.reflected: the per-photon
    // moments' error scaled by the run's ratio of replicate to per-photon variance
    // (stable per cell, honest in total; generator.h).
    double transmitted_error = 0, reflected_error = 0;
    // Per-photon means of T^2 and R^2 (a photon's T: the sum of its ends there).
    double t2 = 0, r2 = 0;
    // The variance of the account's T and R (dh) from the replicates: sum over
    // rounds r of n_r^2 Var(round mean), so that the variance of the cell's mean is
    // dh_t_rep / photons^2 (its bins' variances are RunTally::trans_var).
    double dh_t_rep = 0, dh_r_rep = 0;
    // Photons traced for this cell (all rounds of a --target-error run).
    std::uint64_t photons = 0;
};

struct RunTally {
    RunSide side = RunSide::backward;
    int n_in = 0, n_out = 0;
    std::vector<float> trans, refl;                        // Y fractions
    std::vector<float> trans_x, trans_z, refl_x, refl_z;   // CIE X and Z fractions (colour runs)
    // Variance of each bin's mean, from the spread of the cell's independent
    // replicates (generator.h; GenerateConfig::bin_variance).
    std::vector<float> trans_var, refl_var;
    std::vector<CellTally> cells;                          // per incident cell

    std::size_t index(int b, int j) const { return std::size_t(b) * n_out + j; }
    bool has_colour() const { return !trans_x.empty(); }
};

// Hemispherical and normal-incidence summaries of a run.
struct RunSummary {
    double normal_t = 0, normal_r = 0;  // averaged over IncidentBasis::normal_cells
    double hemi_t = 0, hemi_r = 0;      // projected-solid-angle weighted over all cells
    double hemi_t_error = 0, hemi_r_error = 0;
    EnergyAccount worst;                // the cell whose account strays furthest from 1
};

// The estimated error of one block of the output (one run's transmission or
// reflection): F is a bin's flux fraction (tallies above), F_rms =
// sqrt(sum var F) / sqrt(sum F^2) over all (in, out) bins, dh the directional-
// hemispherical value of an incident cell (issue 11's definitions).
struct BlockError {
    RunSide side = RunSide::backward;
    bool transmission = true;
    double f_rms = 0;       // over the full-resolution bins
    double leaf_f_rms = 0;  // over the leaves of the tree written (trees), else f_rms
    // Trees: the estimated RMS error of the tree written against the true
    // values, relative like F_rms: the noise of its leaves plus the spread of the
    // true values that its merged leaves hide (error_estimate.h); f_rms otherwise.
    double tree_error = 0;
    // Trees: the F_rms by which a second run's tree would differ from this one,
    // sqrt((leaf_f_rms^2 + tree_error^2) / 2): the leaves' noise plus half the
    // spread the merged leaves hide. The rule merges a block whose spread is near
    // its noise, a decision another run's noise flips about half the time, and
    // where one tree merges and the other does not they differ by that spread.
    // Against two seeds' trees on the grey blinds: -1 % .. -14 % (BENCHMARKS.md),
    // where the leaf noise alone is 14-19 % low. f_rms otherwise (the three are equal).
    double tree_f_rms() const { return std::sqrt(0.5 * (leaf_f_rms * leaf_f_rms + tree_error * tree_error)); }
    // Trees: the Lambertian part libBSDF takes from the Y tree written (pi times
    // its least value; Radiance renders it smoothly and samples the rest), and
    // the values of 0 it stores (rank 3: in its live half). Reflection keeps
    // none (zero_fill.h); a transmission zero is a direction no photon reached:
    // blocked by the geometry, or undersampled. -1 and 0 for Klems.
    double lambertian = -1;
    std::uint64_t zero_leaves = 0;
    double dh_rms = 0;      // RMS over incident cells of the standard error of dh
    double dh_worst = 0;    // the largest of those
    // The target test: leaf_f_rms^2 = sum(cell_var) / sum_f2, where cell_var[b] is
    // incident cell b's part of the numerator (it falls as 1/photons of the cell).
    double sum_f2 = 0;
    std::vector<double> cell_var;
};

// What a --target-error run did (GenerateConfig::target_error).
struct TargetOutcome {
    double target = 0;          // the target (a fraction); 0: no target
    int rounds = 1;             // sampling rounds traced
    bool met = false;           // every block's estimate at or below the target
    bool capped = false;        // stopped by GenerateConfig::max_photons
    double worst = 0;           // the largest block estimate at the end
};

// What one rank of a run over ranks did (GenerateConfig::ranks).
struct RankFigures {
    int rank = 0, threads = 1;
    std::string host;
    std::uint64_t photons = 0, rays = 0;
    double busy = 0;  // seconds its threads traced, summed
    std::uint64_t bytes = 0;  // message bytes between it and rank 0 (units and results)
};

struct GenerateResult {
    IncidentBasis basis;
    std::uint64_t nx = 0, ny = 0;       // aperture strata (§4)
    std::uint64_t photons_per_cell = 0; // Ns = nx*ny, the first round (all rounds: CellTally::photons)
    std::uint64_t photons = 0;          // all photons traced
    std::uint64_t rays = 0;             // ray queries they needed
    double seconds = 0;
    bool rgb_transport = false;         // RGB throughput traced; Visible = Y of the RGB tallies
    // The scene scatters diffusely (a material it uses has a Lambertian part):
    // then every reflected direction sees lit surfaces, and a reflection bin
    // of 0 is one no path reached, not a dark one (zero_fill.h). A mirror or
    // a glass pane has true zeros.
    bool diffuse = false;
    int threads = 1;                    // worker threads used (GenerateConfig::threads, at most the cores)
    std::vector<RunTally> runs;         // backward first, then forward (§10.2)
    TargetOutcome target;
    // Block estimates of the last round of a --target-error run (empty otherwise).
    std::vector<BlockError> errors;
    // Over ranks, on rank 0: each rank's figures (empty in one process).
    std::vector<RankFigures> ranks;

    const RunTally* run(RunSide s) const {
        for (const RunTally& r : runs)
            if (r.side == s) return &r;
        return nullptr;
    }
    RunSummary summary(const RunTally& run) const;
};

}  // namespace bsdf
