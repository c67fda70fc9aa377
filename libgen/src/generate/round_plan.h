// Steps 4b to 6 of generate() (generator.cpp): the cells' dh errors
// (calibrate_errors), and for target runs the photons of the next round
// (next_round) and each cell's split count (choose_splits). Internal to
// src/generate/.
#pragma once

#include <cstdint>
#include <vector>

#include <libgen/generate/tallies.h>

namespace bsdf::detail {

// A cell's future photons: cost (ray queries) and per-photon variance of its
// run's transmission [0] and reflection [1] blocks.
struct Future {
    double cost = 1;
    double var[2] = {0, 0};
    bool traced = false;  // a cell of this run (GenerateConfig::only_cells)
};

struct RoundZero {  // a cell's round-0 figures
    double within[2] = {0, 0};  // sums over photons of the children's variance, T and R
    std::uint64_t rays = 0;
};

// Step 4b (round_plan.cpp).
void calibrate_errors(RunTally& run);

// A cell started afresh at a new split count (round_plan.cpp).
void reset_cell(RunTally& run, int b);

// Step 5 (round_plan.cpp).
std::vector<std::vector<std::uint64_t>> next_round(const std::vector<BlockError>& errors,
                                                   const std::vector<RunTally>& runs,
                                                   const std::vector<std::vector<Future>>& future, double target,
                                                   std::uint64_t done, std::uint64_t cap);

// Step 6 (round_plan.cpp).
void choose_splits(const std::vector<BlockError>& errors, const std::vector<RunTally>& runs,
                   const std::vector<std::vector<RoundZero>>& zero, int base, double target,
                   std::vector<std::vector<int>>& split, std::vector<std::vector<Future>>& future);

}  // namespace bsdf::detail
