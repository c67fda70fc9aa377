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

#include <cstdint>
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
    // Standard errors of account.transmitted and account.reflected (from the
    // per-photon second moments).
    double transmitted_error = 0, reflected_error = 0;
};

struct RunTally {
    RunSide side = RunSide::backward;
    int n_in = 0, n_out = 0;
    std::vector<float> trans, refl;                        // Y fractions
    std::vector<float> trans_x, trans_z, refl_x, refl_z;   // CIE X and Z fractions (colour runs)
    std::vector<float> trans_var, refl_var;                // variance of each mean (when requested)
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

struct GenerateResult {
    IncidentBasis basis;
    std::uint64_t nx = 0, ny = 0;       // aperture strata (§4)
    std::uint64_t photons_per_cell = 0; // Ns = nx*ny
    std::uint64_t photons = 0;          // all photons traced
    std::uint64_t rays = 0;             // ray queries they needed
    double seconds = 0;
    bool rgb_transport = false;         // RGB throughput traced; Visible = Y of the RGB tallies
    int threads = 1;                    // worker threads used (GenerateConfig::threads, at most the cores)
    std::vector<RunTally> runs;         // backward first, then forward (§10.2)

    const RunTally* run(RunSide s) const {
        for (const RunTally& r : runs)
            if (r.side == s) return &r;
        return nullptr;
    }
    RunSummary summary(const RunTally& run) const;
};

}  // namespace bsdf
