// Bsdf::to_klems: trees converted to Klems matrices keep their values (acceptance 4).
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/radiance_perturbation.h>
#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/xml/xml_reader.h>

#include "bsdf_test_data.h"
#include "bsdf_helpers.h"

using namespace bsdf;
using namespace bsdf_test;

// ------------------------------------------------------------ acceptance 4

TEST_CASE("bsdf: to_klems of the constant tree transmits 0.8 from every patch") {
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    KlemsConversion cfg;
    cfg.samples = 16;
    const BsdfDocument k = b.to_klems(cfg);
    REQUIRE(k.blocks.size() == 2);
    CHECK(k.blocks[0].direction == BlockDirection::TransmissionBack);
    CHECK(k.blocks[1].direction == BlockDirection::TransmissionFront);
    for (const DataBlock& blk : k.blocks) {
        const KlemsMatrix& m = blk.matrix();
        for (int i = 0; i < m.incident.size(); ++i) {
            double t = 0;
            for (int o = 0; o < m.exiting.size(); ++o) t += m.at(o, i) * m.exiting.lambda(o);
            CHECK(t == doctest::Approx(0.8).epsilon(1e-6));
        }
    }
}

// A Klems matrix holds patch averages: its directional-hemispherical value for
// incident patch i is the tree's value averaged over the patch. The tree's own
// value at the patch centre differs from that average by up to 16 % in the
// 65-75 degree band (the TT3 rows are 1/64 wide in p0 and the value steps from
// row to row), so the comparison is made with the patch average; the centre
// values are compared where the tree is constant across the patch.
TEST_CASE("bsdf: to_klems of pyradiance TT3 keeps directional-hemispherical values within 1%") {
    BsdfDocument doc;
    if (!load("xml/pyradiance_t3_tt3.xml", doc)) return;
    const Bsdf tree(doc);
    KlemsConversion cfg;
    // 256 samples per patch pair: the back transmission is the transpose of the
    // front one, whose entries (not row sums) carry the Monte Carlo noise, 1.5 %
    // per patch at 32 and 0.15 % at 256.
    cfg.samples = 256;
    const BsdfDocument kd = tree.to_klems(cfg);
    REQUIRE(kd.blocks.size() == 3);  // Reflection Back, Transmission Back, Transmission Front (reciprocity)
    const Bsdf klems(kd);
    const KlemsBasis& B = KlemsBasis::full();
    int centre_checked = 0;
    double worst = 0, worst_back = 0;
    for (unsigned flags : {kT, kR}) {
        for (int p = 0; p < B.size(); ++p) {
            const KlemsForm f = KlemsForm::FrontIncident;
            // The tree is isotropic: its value depends on theta only, so the
            // patch average is a 1-D mean over cos^2 theta (patch_direction's u.x).
            double avg = 0, lo = 1e300, hi = -1e300;
            const int n = 2048;
            for (int a = 0; a < n; ++a) {
                const double v = tree.direct_hemi(B.patch_direction(f, p, {(a + 0.5) / n, 0.5}), flags);
                avg += v;
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
            avg /= n;
            const double got = klems.direct_hemi(B.patch_center(f, p), flags);
            CAPTURE(p);
            CAPTURE(flags);
            CHECK(got == doctest::Approx(avg).epsilon(0.01).scale(0));  // relative
            worst = std::max(worst, std::fabs(got / avg - 1));
            if (hi - lo <= 1e-9 * hi) {
                CHECK(got == doctest::Approx(tree.direct_hemi(B.patch_center(f, p), flags)).epsilon(1e-9).scale(0));
                ++centre_checked;
            }
        }
    }
    // Back transmission: the tree answers by reciprocity but cannot integrate
    // from the back, so integrate eval numerically over the exiting square.
    for (int p : {0, 3, 30, 61, 100, 121, 139}) {
        const int n = 16, m = 384;
        double avg = 0;
        for (int a = 0; a < n; ++a) {
            const Vec3 in = B.patch_direction(KlemsForm::BackIncident, p, {(a + 0.5) / n, 0.5});
            double s = 0;
            for (int x = 0; x < m; ++x)
                for (int y = 0; y < m; ++y) s += tree.eval(in, exiting_from_square({(x + 0.5) / m, (y + 0.5) / m}, 1));
            avg += s * kPi / (m * m);
        }
        avg /= n;
        const double got = klems.direct_hemi(B.patch_center(KlemsForm::BackIncident, p), kT);
        CAPTURE(p);
        // In the 75-90 degree band this midpoint reference itself is only good to
        // about 1 % (patch 139: 0.02972 here, 0.03002 with 32 x 512^2 points).
        CHECK(got == doctest::Approx(avg).epsilon(p >= 133 ? 0.02 : 0.01).scale(0));
        worst_back = std::max(worst_back, std::fabs(got / avg - 1));
    }
    MESSAGE("patch averages: largest relative difference " << worst << " (front), " << worst_back << " (back)");
    CHECK(centre_checked > 0);
}

// Acceptance 4 as worded: with centre incidence the matrix keeps the tree's own
// directional-hemispherical value at every Klems patch centre. The tree has its
// own values for light arriving on the front (its blocks are Reflection Back and
// Transmission Back); from the back a rank-3 tree answers point queries by
// reciprocity but cannot integrate (tensor-tree.md §9.2), so there is no value of
// its own to compare with there.
TEST_CASE("bsdf: to_klems with centre incidence keeps the TT3 values at every patch centre within 1%") {
    BsdfDocument doc;
    if (!load("xml/pyradiance_t3_tt3.xml", doc)) return;
    const Bsdf tree(doc);
    KlemsConversion cfg;
    cfg.samples = 32;
    cfg.incidence = KlemsConversion::Incidence::PatchCentre;
    const Bsdf klems(tree.to_klems(cfg));
    const KlemsBasis& B = KlemsBasis::full();
    double worst = 0, worst_average = 0;
    const Bsdf averaged = [&] {
        KlemsConversion a = cfg;
        a.incidence = KlemsConversion::Incidence::PatchAverage;
        return Bsdf(tree.to_klems(a));
    }();
    for (unsigned flags : {kT, kR})
        for (int p = 0; p < B.size(); ++p) {
            const Vec3 c = B.patch_center(KlemsForm::FrontIncident, p);
            const double want = tree.direct_hemi(c, flags), got = klems.direct_hemi(c, flags);
            CAPTURE(p);
            CAPTURE(flags);
            CHECK(got == doctest::Approx(want).epsilon(1e-9).scale(0));  // 1 % asked; exact here
            worst = std::max(worst, std::fabs(got / want - 1));
            worst_average = std::max(worst_average, std::fabs(averaged.direct_hemi(c, flags) / want - 1));
        }
    MESSAGE("largest relative difference at a patch centre: " << worst << " (patch-average matrix: "
                                                              << worst_average << ")");
    // The default patch-average matrix does not keep the centre values: the tree
    // changes within some patches by far more than 1 %.
    CHECK(worst_average > 0.05);
}

TEST_CASE("bsdf: to_klems is deterministic and independent of threads") {
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_d3_refl_tt4.xml"));
    KlemsConversion a;
    a.basis = KlemsKind::Quarter;
    a.samples = 8;
    a.threads = 1;
    KlemsConversion c = a;
    c.threads = 2;
    const BsdfDocument x = b.to_klems(a), y = b.to_klems(c);
    REQUIRE(x.blocks.size() == y.blocks.size());
    for (std::size_t k = 0; k < x.blocks.size(); ++k) CHECK(x.blocks[k].matrix().values == y.blocks[k].matrix().values);
    // Centre incidence, importance and uniform estimators (a rank-3 tree's back
    // transmission uses the uniform one).
    const Bsdf t3 = Bsdf::load(testdata::local("pyradiance_blindsT3_tt3_recoverline.xml"));
    for (auto method : {KlemsConversion::Method::Importance, KlemsConversion::Method::Uniform}) {
        KlemsConversion p = a;
        p.incidence = KlemsConversion::Incidence::PatchCentre;
        p.method = method;
        KlemsConversion q = p;
        q.threads = 2;
        const BsdfDocument u = t3.to_klems(p), v = t3.to_klems(q);
        REQUIRE(u.blocks.size() == v.blocks.size());
        for (std::size_t k = 0; k < u.blocks.size(); ++k)
            CHECK(u.blocks[k].matrix().values == v.blocks[k].matrix().values);
        // and not the patch-average matrix
        KlemsConversion avg = p;
        avg.incidence = KlemsConversion::Incidence::PatchAverage;
        CHECK(t3.to_klems(avg).blocks[0].matrix().values != u.blocks[0].matrix().values);
    }
}

