// checkBSDF's reciprocity figures (reciprocity.h): Klems files give Radiance's
// checkBSDF numbers to its printed digit; trees agree within sampling noise;
// pairs of two zeros are counted apart instead of making the mean NaN.
#include <doctest/doctest.h>

#include <cmath>

#include <libreduce/tree/grid.h>
#include <libreduce/bsdf/reciprocity.h>
#include <libreduce/tree/tensor_tree.h>

#include "bsdf_test_data.h"

using namespace bsdf;

namespace {

// The three numbers as checkBSDF prints them (%5.1f of the percentages).
void check_printed(const ReciprocityStats& s, double min_pct, double avg_pct, double max_pct) {
    REQUIRE(s.checked);
    REQUIRE(s.pairs > 0);
    INFO("min " << 100 * s.min << " avg " << 100 * s.mean << " max " << 100 * s.max);
    CHECK(std::fabs(100 * s.min - min_pct) <= 0.05);
    CHECK(std::fabs(100 * s.mean - avg_pct) <= 0.05);
    CHECK(std::fabs(100 * s.max - max_pct) <= 0.05);
}

}  // namespace

TEST_CASE("reciprocity: Klems matrices give Radiance checkBSDF's min / avg / max") {
    // frads blinds30: checkBSDF prints Interior Refl 0.0 8.3 82.8, and 0 0 0 for
    // the missing exterior reflection and the lone transmission.
    const Bsdf b = Bsdf::load(testdata::local("frads_blinds30_klems.xml"));
    const ReciprocityStats in = reciprocity(b, ReciprocityCheck::InteriorReflection);
    check_printed(in, 0.0, 8.3, 82.8);
    CHECK(in.pairs + in.skipped == 145u * 145u);  // every patch pair visited
    CHECK_FALSE(reciprocity(b, ReciprocityCheck::ExteriorReflection).checked);
    CHECK_FALSE(reciprocity(b, ReciprocityCheck::Transmission).checked);
    // metal grate, all four blocks: 0.0 15.4 50.0 | 0.0 15.4 49.2 | 0.0 16.1 66.4.
    const Bsdf g = Bsdf::load(testdata::local("pyradiance_metalGrate_klems.xml"));
    check_printed(reciprocity(g, ReciprocityCheck::InteriorReflection), 0.0, 15.4, 50.0);
    check_printed(reciprocity(g, ReciprocityCheck::ExteriorReflection), 0.0, 15.4, 49.2);
    check_printed(reciprocity(g, ReciprocityCheck::Transmission), 0.0, 16.1, 66.4);
    // sawtooth: 0.0 5.6 99.4.
    check_printed(reciprocity(Bsdf::load(testdata::local("radiance_sawtooth_klems.xml")),
                              ReciprocityCheck::InteriorReflection),
                  0.0, 5.6, 99.4);
}

TEST_CASE("reciprocity: trees agree with checkBSDF within sampling noise, deterministically") {
    // Ignis d3_refl (rank 4): checkBSDF 0.0 45.6 93.7 for both reflections. The
    // maximum comes from the extreme cell pair, the mean from random points.
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_d3_refl_tt4.xml"));
    for (ReciprocityCheck c : {ReciprocityCheck::InteriorReflection, ReciprocityCheck::ExteriorReflection}) {
        const ReciprocityStats s = reciprocity(b, c);
        REQUIRE(s.checked);
        CHECK(s.min < 0.0005);
        CHECK(std::fabs(s.mean - 0.456) < 0.005);
        CHECK(std::fabs(s.max - 0.937) < 0.0005);
        const ReciprocityStats again = reciprocity(b, c);
        CHECK(again.mean == s.mean);  // fixed seed: the same figures every run
        CHECK(again.pairs == s.pairs);
    }
    // pyradiance t3 (rank 3): checkBSDF 0.0 12.8 27.6.
    if (const auto p = testdata::shared_or_skip("xml/pyradiance_t3_tt3.xml")) {
        const ReciprocityStats s = reciprocity(Bsdf::load(*p), ReciprocityCheck::InteriorReflection);
        REQUIRE(s.checked);
        CHECK(std::fabs(s.mean - 0.128) < 0.003);
        CHECK(std::fabs(s.max - 0.276) < 0.003);
    }
}

TEST_CASE("reciprocity: an exactly reciprocal tree with empty cells scores 0 and counts the zero pairs") {
    // A rank-4 reflection grid, 8 x 8 cells per direction, of uneven values with
    // some cells empty (as an undersampled genbsdf tree has them), made reciprocal
    // by rttree_reduce's -a averaging and stored as one full-resolution leaf.
    const int n = 8;
    Grid grid(4, 3);
    for (int ix = 0; ix < n; ++ix)
        for (int iy = 0; iy < n; ++iy)
            for (int ox = 0; ox < n; ++ox)
                for (int oy = 0; oy < n; ++oy) {
                    const int c[4] = {ix, iy, ox, oy};
                    const int h = (ix * 7 + iy * 13 + ox * 5 + oy * 11) % 9;
                    grid.ref(c) = h < 2 ? 0.0f : float(0.05 * h);
                }
    auto doc_of = [](const Grid& g) {
        BsdfDocument d;
        d.structure = DataStructure::TensorTree4;
        DataBlock b;
        b.direction = BlockDirection::ReflectionBack;
        b.spectrum = Spectrum::Visible;
        b.data = TensorTree::from_grid(g);
        d.blocks = {b};
        return d;
    };
    const ReciprocityStats raw = reciprocity(Bsdf(doc_of(grid)), ReciprocityCheck::InteriorReflection);
    reciprocity_average(grid);
    const ReciprocityStats avg = reciprocity(Bsdf(doc_of(grid)), ReciprocityCheck::InteriorReflection);
    REQUIRE(raw.checked);
    REQUIRE(avg.checked);
    MESSAGE("not averaged: mean " << raw.mean << " (" << raw.pairs << " pairs, " << raw.skipped
                                  << " skipped); averaged: max " << avg.max << " (" << avg.pairs << " pairs, "
                                  << avg.skipped << " skipped)");
    CHECK(raw.mean > 0.1);  // the unaveraged grid is far from reciprocal
    CHECK(avg.max < 1e-6);  // the averaged one exactly (single-precision values)
    CHECK(avg.mean < 1e-6);
    // Cells that are zero in both directions of a pair survive the averaging and
    // are counted apart. checkBSDF's quadtree always goes down to 16 x 16 squares,
    // finer than these cells: 256 inner points for each of 256 outer ones.
    CHECK(avg.skipped > 0);
    CHECK(avg.pairs + avg.skipped == 256u * 256u);
}
