// noise_reduce: the reduced tree's leaves, round trips, reduce_like, rank 3, reciprocity, refusals, errors.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

#include "noise_reduce_helpers.h"

using namespace bsdf;
using namespace noise_reduce_test;

TEST_CASE("noise_reduce: leaves are the means of their cells; the text and XML round trip") {
    Grid v(4, 4), var(4, 4);
    noisy_peak(v, var, 5);
    const Grid orig = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    REQUIRE(count_leaves(t.tree, 0) > 10);
    REQUIRE(count_leaves(t.tree, 1) > 10);
    // Every leaf cell's value is the mean of the grid cells it covers; the leaf
    // layout (child order of branches, dimension 0 slowest in blocks) is what
    // makes each cell land in the right box.
    std::uint64_t zeros = 0;
    t.tree.for_each_cell([&](const TreeCell& cell) {
        const int n = 16, s = int(std::lround(cell.edge * n));
        int lo[4];
        for (int d = 0; d < 4; ++d) lo[d] = int(std::lround(cell.lo[d] * n));
        double sum = 0;
        for_each_in_box(4, lo, s, [&](const int* c) { sum += orig.at(c); });
        CHECK(cell.value == doctest::Approx(sum / std::pow(s, 4)).epsilon(1e-6));
        zeros += cell.value == 0.0f;
    });
    CHECK(zeros == t.zero_values);
    CHECK(zeros > 0);

    // Text: the same nodes back, values as printed.
    const std::string text = encode_tree(t.tree);
    const TensorTree back = decode_tree(text, 4);
    CHECK(back.nodes() == t.tree.nodes());
    CHECK(encode_tree(back) == text);
    for_each_cell(orig, [&](const int* c) {
        const float a = at_cell(t.tree, c, 16), b = at_cell(back, c, 16);
        CHECK(b == doctest::Approx(a).epsilon(5e-4));
    });

    // XML: written, read, and evaluated by the BSDF library at cell centres.
    BsdfDocument doc;
    doc.structure = DataStructure::TensorTree4;
    DataBlock blk;
    blk.direction = BlockDirection::TransmissionFront;
    blk.spectrum = Spectrum::Visible;
    blk.data = t.tree;
    doc.blocks = {blk};
    const BsdfDocument read = parse_bsdf_document(bsdf_document_to_string(doc, WriteConfig{}), "noise.xml");
    REQUIRE(read.blocks.size() == 1);
    CHECK(read.blocks[0].tree().nodes() == t.tree.nodes());
    const Bsdf b(read);
    CHECK(b.lambertian(BlockDirection::TransmissionFront) == 0.0);  // the zero band: nothing is extracted
    int checked = 0;
    for (int ix = 0; ix < 16; ix += 3)
        for (int iy = 0; iy < 16; iy += 5)
            for (int ox = 0; ox < 16; ++ox)
                for (int oy = 0; oy < 16; ++oy) {
                    const Vec3 in = rank4_incident_center(ix, iy, 16, incident_side(blk.direction));
                    const Vec3 out = exiting_center(ox, oy, 16, exiting_side(blk.direction));
                    const GridCell cell = rank4_cell(in, out, 16);
                    REQUIRE(cell == GridCell{ix, iy, ox, oy});
                    const int c[4] = {ix, iy, ox, oy};
                    CHECK(b.eval(in, out) == doctest::Approx(at_cell(back, c, 16)).epsilon(1e-6));
                    ++checked;
                }
    CHECK(checked == 6 * 4 * 256);
}

TEST_CASE("noise_reduce: reduce_like gives box means in the shape of another tree") {
    Grid v(4, 4), var(4, 4);
    noisy_peak(v, var, 9);
    Grid u(4, 4);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> uni(0.1f, 0.4f);
    for (std::size_t i = 0; i < u.size(); ++i) u.data()[i] = uni(rng);
    const Grid vcopy = v;
    const NoiseTree t = reduce_noise_aware(v, var, automatic());
    REQUIRE(count_leaves(t.tree, 0) > 10);
    REQUIRE(count_leaves(t.tree, 1) > 10);
    // The reducer's own grid gives back its tree exactly.
    CHECK(reduce_like(vcopy, t.tree) == t.tree);
    const TensorTree like = reduce_like(u, t.tree);
    CHECK(like.nodes() == t.tree.nodes());
    REQUIRE(like.values().size() == t.tree.values().size());
    like.for_each_cell([&](const TreeCell& cell) {
        const int n = 16, s = int(std::lround(cell.edge * n));
        int lo[4];
        for (int d = 0; d < 4; ++d) lo[d] = int(std::lround(cell.lo[d] * n));
        double sum = 0;
        for_each_in_box(4, lo, s, [&](const int* c) { sum += u.at(c); });
        CHECK(cell.value == doctest::Approx(sum / std::pow(s, 4)).epsilon(1e-6));
    });
    // A leaf of several values is split into one box per value.
    TensorTree four(4);
    four.nodes().push_back({0, 1});
    four.values().assign(16, 0.0f);
    const TensorTree quarters = reduce_like(u, four);
    const int c[4] = {8, 0, 8, 0};  // value (1, 0, 1, 0) of the 2^4 leaf: index 8 + 2
    double sum = 0;
    for_each_in_box(4, c, 8, [&](const int* k) { sum += u.at(k); });
    CHECK(quarters.values()[10] == doctest::Approx(sum / 4096).epsilon(1e-6));
    CHECK_THROWS_AS(reduce_like(Grid(3, 4), t.tree), std::invalid_argument);
    CHECK_THROWS_AS(reduce_like(Grid(4, 2), TensorTree::from_grid(Grid(4, 3))), std::invalid_argument);
    CHECK_THROWS_AS(reduce_like(u, TensorTree(4)), std::invalid_argument);
}

TEST_CASE("noise_reduce: rank 3 keeps the dead half as zero leaves") {
    Grid v(3, 3), var(3, 3);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = c[1] < 4 ? 1.0f : 3.0f;  // constant in each half of dimension 1
        var.ref(c) = 1e-4f;
    });
    NoiseTree t = reduce_noise_aware(v, var, conf(0));
    // Root children: bit 0 = ix >= 4 (dead), bit 1 = ox >= 4.
    const std::string quad = "    { 1.000000e+00 }\n    { 0.000000e+00 }\n    { 3.000000e+00 }\n    { 0.000000e+00 }\n";
    const std::string expect = "{\n" + quad + quad + "}\n";
    CHECK(encode_tree(t.tree) == expect);
    CHECK(t.zero_values == 4);
    // Four live leaves of 64 cells, |L| var_L = 64 * 1e-4 / 64 each, over 128 cells of 1 and 128 of 3.
    CHECK(t.leaf_rel_rms == doctest::Approx(std::sqrt(4 * 1e-4) / std::sqrt(128 * 1.0 + 128 * 9.0)).epsilon(1e-6));
    CHECK(decode_tree(encode_tree(t.tree), 3).nodes() == t.tree.nodes());
    // A constant live half does not merge with the dead half here: the root's
    // E_leaf = 512 (2 - 1)^2 - (511/512) 256 + 256/512 = 257 against
    // 4 (-(63/64) 64 + 1) = -248 for the live children (and 0 for the dead ones).
    Grid w(3, 3), wvar(3, 3);
    for (std::size_t i = 0; i < w.size(); ++i) w.data()[i] = 2.0f, wvar.data()[i] = 1.0f;
    const std::string split = "{\n" + std::string("    { 2.000000e+00 }\n    { 0.000000e+00 }\n") +
                              "    { 2.000000e+00 }\n    { 0.000000e+00 }\n    { 2.000000e+00 }\n" +
                              "    { 0.000000e+00 }\n    { 2.000000e+00 }\n    { 0.000000e+00 }\n}\n";
    t = reduce_noise_aware(w, wvar, conf(0));
    CHECK(encode_tree(t.tree) == split);
    // g = 1: one block straddling the dead half.
    Grid s(3, 1), svar(3, 1);
    s.data()[0] = 1, s.data()[1] = 2, s.data()[2] = 3, s.data()[3] = 4;
    for (int i = 0; i < 4; ++i) svar.data()[i] = 1e-6f;
    t = reduce_noise_aware(s, svar, conf(0));
    CHECK(encode_tree(t.tree) ==
          "{ 1.0000000 2.0000000 3.0000000 4.0000000 0.000e+00 0.000e+00 0.000e+00 0.000e+00 }\n");
}

TEST_CASE("noise_reduce: reciprocity averaging of values and variances") {
    // Rank 3: mirror pairs (oy, 3 - oy) are averaged, variances (va + vb)/4, as
    // the cells are read: the grids themselves are left as they are.
    Grid v(3, 2), var(3, 2);
    for_each_cell(v, [&](const int* c) {
        v.ref(c) = float(10 + 4 * c[2]);
        var.ref(c) = float(1 + c[2]);
    });
    const Grid v0 = v, var0 = var;
    NoiseReduceConfig k = conf(0);
    k.reciprocity_average = true;
    const NoiseTree t = reduce_noise_aware(v, var, k);
    for (std::size_t i = 0; i < v.size(); ++i) {
        CHECK(v.data()[i] == v0.data()[i]);
        CHECK(var.data()[i] == var0.data()[i]);
    }
    // All live cells average to 16 (e.g. (10 + 22)/2): one value per root child.
    CHECK(encode_tree(t.tree).find("1.600000e+01") != std::string::npos);
    CHECK(t.tree.values().size() == 8);
    // Without averaging: a block of oy 0-1 (values 10 and 14, variances 1 and
    // 2) has E_leaf = 32 - (7/8) 12 + 12/8 = 23 > 12 and keeps its cells; one
    // of oy 2-3 (18 and 22, 3 and 4) has 32 - (7/8) 28 + 28/8 = 11 <= 28 and
    // merges: 2 blocks of 8 values, 2 of one, 4 dead zero leaves.
    CHECK(reduce_noise_aware(v, var, conf(0)).tree.values().size() == 2 * 8 + 2 + 4);
    // Rank 4: the pair (I, O) ~ (rev O, rev I); the self-paired cells stay. The
    // tree equals the tree of grids averaged beforehand (values by
    // reciprocity_average, variances by hand), without averaging.
    Grid r(4, 2), rvar(4, 2);
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> uni(1, 2);
    for (std::size_t i = 0; i < r.size(); ++i) r.data()[i] = uni(rng), rvar.data()[i] = uni(rng);
    Grid ra = r, rva = rvar;
    reciprocity_average(ra);
    const int S = 4;
    for_each_cell(rvar, [&](const int* c) {
        const int p[4] = {S - 1 - c[2], S - 1 - c[3], S - 1 - c[0], S - 1 - c[1]};
        if (p[0] != c[0] || p[1] != c[1] || p[2] != c[2] || p[3] != c[3])
            rva.ref(c) = 0.25f * (rvar.at(c) + rvar.at(p));
    });
    const int self[4] = {3, 2, 0, 1};  // I = (0, 1) = O: (rev I, O) is its own partner
    CHECK(ra.at(self) == r.at(self));
    for (double pen : {0.0, 1.0, -1.0}) {
        NoiseReduceConfig a = conf(0), b = conf(0);
        a.size_penalty = b.size_penalty = pen;
        a.reciprocity_average = true;
        const NoiseTree x = reduce_noise_aware(r, rvar, a), y = reduce_noise_aware(ra, rva, b);
        CHECK(x.tree == y.tree);
        CHECK(x.estimated_rel_error == doctest::Approx(y.estimated_rel_error).epsilon(1e-9));
        CHECK(x.size_penalty == y.size_penalty);
    }
}

TEST_CASE("noise_reduce: bad shapes, tolerances, penalties and values are refused") {
    Grid v(4, 2), var3(3, 2), var4(4, 3), var(4, 2);
    CHECK_THROWS_AS(reduce_noise_aware(v, var3, conf(0)), std::invalid_argument);
    CHECK_THROWS_AS(reduce_noise_aware(v, var4, conf(0)), std::invalid_argument);
    Grid empty;
    CHECK_THROWS_AS(reduce_noise_aware(empty, empty, conf(0)), std::invalid_argument);
    for (double tol : {-0.01, -1.0, std::nan("")}) {
        CAPTURE(tol);
        CHECK_THROWS_AS(reduce_noise_aware(v, var, automatic(tol)), std::invalid_argument);
        NoiseReduceConfig k = conf(1);
        k.tolerance = tol;
        CHECK_THROWS_AS(reduce_noise_aware(v, var, k), std::invalid_argument);
    }
    CHECK_THROWS_AS(reduce_noise_aware(v, var, conf(std::nan(""))), std::invalid_argument);
    // The limits themselves are accepted.
    CHECK_NOTHROW(reduce_noise_aware(v, var, automatic(0)));
    CHECK_NOTHROW(reduce_noise_aware(v, var, conf(0)));
    var.data()[37] = -1.0f;
    try {
        reduce_noise_aware(v, var, conf(0));
        FAIL("no exception");
    } catch (const std::invalid_argument& e) {
        CHECK(std::string(e.what()) == "noise-aware reduction: variance 38 is -1 (must be finite and >= 0)");
    }
    var.data()[37] = std::numeric_limits<float>::infinity();
    CHECK_THROWS_WITH(reduce_noise_aware(v, var, automatic()),
                      "noise-aware reduction: variance 38 is inf (must be finite and >= 0)");
    var.data()[37] = 0.0f;
    v.data()[5] = std::nanf("");
    CHECK_THROWS_WITH(reduce_noise_aware(v, var, conf(0)),
                      "noise-aware reduction: value 6 is nan (must be finite and >= 0)");
}

TEST_CASE("noise_reduce: leaf_rel_rms and estimated_rel_error of an unmerged grid") {
    // Spread far above the noise: no merge at penalty 0; every value is a leaf
    // of one cell, so both errors are sqrt(sum var / sum v^2).
    Grid v(4, 3), var(4, 3);
    std::mt19937 rng(6);
    std::uniform_real_distribution<float> uni(1.0f, 2.0f), small(1e-7f, 1e-6f);
    for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = uni(rng), var.data()[i] = small(rng);
    const double want = std::sqrt(sum_of(var) / sum_squares(v));
    const NoiseTree t = reduce_noise_aware(v, var, conf(0));
    CHECK(t.leaves == v.size());
    CHECK(count_leaves(t.tree, 1) == v.size() / 16);
    CHECK(t.leaf_rel_rms == doctest::Approx(want).epsilon(1e-9));
    CHECK(t.estimated_rel_error == doctest::Approx(want).epsilon(1e-9));
}

// The root (the one node that spans both halves; at g = 1 the one level-1
// block) never merges: a noisy live half merged with the dead half's zeros
// would read half its value.
TEST_CASE("noise_reduce: rank 3 never merges the live half into the dead half") {
    for (int g : {1, 2, 3}) {
        for (const double s : {1.0, 4.0}) {
            for (const NoiseReduceConfig& k : {conf(0), automatic()}) {
                CAPTURE(g);
                CAPTURE(s);
                CAPTURE(k.size_penalty);
                Grid v(3, g), var(3, g);
                for (std::size_t i = 0; i < v.size(); ++i) v.data()[i] = 1.0f, var.data()[i] = float(s);
                const Grid v0 = v;
                const NoiseTree t = reduce_noise_aware(v, var, k);
                int wrong = 0;
                for_each_cell(v0, [&](const int* c) { wrong += at_cell(t.tree, c, v0.res()) != 1.0f; });
                CHECK(wrong == 0);
            }
        }
    }
}
