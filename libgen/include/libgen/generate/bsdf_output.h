// Tallies -> BSDF values -> the XML document genBSDF's wrapBSDF call would write
// (spec/genbsdf.md §9-13).
//
//  * Klems: BSDF[j][b] = Y(b -> j) / lambda_j, rows = exiting patches (§9); colour
//    adds CIE-X and CIE-Z matrices.
//  * Trees: BSDF(b, j) = Y(b -> j) * N^2/pi on the full grid, reduced by
//    TensorTree::build (rttree_reduce's rule) with percentile p for Y and
//    100 - (100-p)/4 for CIE-u/v; reciprocity averaging (+a) for rank 3 and for
//    rank-4 reflections (§10.3, the intended rule of §11); p < 0 keeps the full grid.
//    With noise_reduce, the Y tree is merged by the bins' variances
//    (noise_reduce.h), and the u/v trees take the Y tree's leaves.
//  * Components and their order (§10.1-10.2): backward run first (Transmission
//    Back, Reflection Back), then forward (Transmission Front, Reflection Front);
//    TT4 leaves out the forward transmission when the backward run exists.
//
// This file sees no geometry (it includes no libgen scene header): the embedded MGF
// arrives as text.
#pragma once

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <libgen/generate/tallies.h>
#include <libreduce/xml/bsdf_document.h>
#include <libreduce/tree/grid.h>
#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

struct PackageConfig {
    double percentile = 90;          // -t
    // --reduce noise: the tree of least expected error from the cells' variances
    // (noise_reduce.h), the smallest within 1 + noise_tolerance of it, instead of
    // the percentile rule.
    bool noise_reduce = false;
    double noise_tolerance = 0.02;
    bool reciprocity_average = true; // +a
    int threads = 0;                 // reduction threads (0: all cores)
    bool window6 = false;            // -W
    std::vector<std::string> field_specs;  // -s "a=b;c=d", in command-line order
    std::string unit = "meter";      // {+|-}geom unit
    bool embed_geometry = true;      // +geom
    std::string mgf;                 // device description in MGF (already re-centred)
    double thickness = 0, width = 0, height = 0;  // in scene units (§2)
    std::vector<std::string> comments;             // "Created by: genBSDF ..."
    // Material fields set after field_specs (genbsdf --band IR: TIR, emissivities,
    // ThermalConductivity), as (nickname, value).
    std::vector<std::pair<std::string, std::string>> extra_fields;
};

// One band of a multi-band file (genbsdf --band): its blocks are labelled with
// `spectrum` (Visible, Solar, NIR). CIE blocks (+C) are written for Visible only.
struct BandResult {
    Spectrum spectrum = Spectrum::Visible;
    const GenerateResult* result = nullptr;
    // The Y trees of its blocks as block_errors reduced them (document order), so
    // that they are not reduced again; null or empty: reduced here.
    const std::vector<TensorTree>* y_trees = nullptr;
};

// The full-resolution BSDF grid of one run's transmission or reflection (§9):
// channel 'Y' (BSDF), 'u' or 'v' (CIE 1976 chromaticity). Trees only.
Grid tally_grid(const GenerateResult& result, const RunTally& run, bool transmission, char channel);
// The Klems BSDF matrix values M[j][b] (row-major, rows = exiting patches) of one
// run's transmission or reflection, channel 'Y', 'X' or 'Z'.
std::vector<double> tally_matrix(const GenerateResult& result, const RunTally& run, bool transmission,
                                 char channel);

// The error estimates of the Visible blocks this configuration writes, in
// document order (error_estimate.h): Klems matrices and unreduced grids at their
// bins, trees at the leaves of the tree written (its reduction is run here, and
// the trees are kept in `y_trees`, when given, for the writer: BandResult).
std::vector<BlockError> block_errors(const GenerateResult& result, const PackageConfig& config,
                                     std::vector<TensorTree>* y_trees = nullptr);

// Writes the document to `path` by the output policy (core/output_file.h: a
// regular file atomically, a device or FIFO as a stream), or to stdout when
// `path` is empty. Returns the writer's warnings.
std::vector<std::string> write_bsdf_xml(const GenerateResult& result, const PackageConfig& config,
                                        const std::string& path, const std::vector<TensorTree>* y_trees = nullptr);
// The same document as a string (tests).
std::string bsdf_xml_string(const GenerateResult& result, const PackageConfig& config,
                            const std::vector<TensorTree>* y_trees = nullptr);

// Several bands in one document, in WINDOW's layout (the WinCalc files): bands in
// the order Solar, Visible, NIR, each with its blocks in the order Transmission
// Front, Transmission Back, Reflection Front, Reflection Back; the geometry once.
// Every band's blocks are those a single-band document of it holds. All results
// must share one basis. Empty `path`: stdout.
std::vector<std::string> write_bsdf_xml(const std::vector<BandResult>& bands, const PackageConfig& config,
                                        const std::string& path);
std::string bsdf_xml_string(const std::vector<BandResult>& bands, const PackageConfig& config);

}  // namespace bsdf
