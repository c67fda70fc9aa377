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

// ------------------------------------------------------------ acceptance 1

TEST_CASE("bsdf: WinCalc directional-hemispherical and diffuse-diffuse values") {
    // published_reference_values.json, wincalc_1layer; WinCalc "front" = XML
    // Transmission/Reflection Front = light from -Z; theta=15/phi=270 = Klems patch 7.
    struct Case {
        const char* file;
        Spectrum spectrum;
        int patch;
        double tf, tb, rf, rb;
    };
    const Case cases[] = {
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Visible, 0, 0.31047899463815937, 0.30602150895903796,
         0.5344427880248926, 0.5269148508207392},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Visible, 7, 0.18908915013271474, 0.19642492311047147,
         0.6030236849087562, 0.598115128255723},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Solar, 0, 0.31122031241939196, 0.3055121860457125,
         0.49682998607761, 0.48843914148877127},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Solar, 7, 0.18931510488433317, 0.19702842428494882,
         0.5648380900997463, 0.5592716214857919},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Visible, 0, 0.31800287586056214, 0.31846106825432047,
         0.4013457878398086, 0.41331982422947433},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Visible, 7, 0.3152257845606048, 0.31568378286086324,
         0.4033776079616432, 0.4154056548643123},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Solar, 0, 0.34156801257842206, 0.34229958084906287,
         0.3990852887738981, 0.4115053282612771},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Solar, 7, 0.3387715394693013, 0.33950516897895855,
         0.4011230428844468, 0.4136275448056302},
    };
    for (const Case& c : cases) {
        BsdfDocument doc;
        if (!load(c.file, doc)) continue;
        CAPTURE(c.file);
        CAPTURE(c.patch);
        const Bsdf b(doc, c.spectrum);
        const KlemsBasis& B = KlemsBasis::full();
        const Vec3 from_front = B.patch_center(KlemsForm::BackIncident, c.patch);   // WINDOW front = -Z
        const Vec3 from_back = B.patch_center(KlemsForm::FrontIncident, c.patch);
        check_published(b.direct_hemi(from_front, kT), c.tf, 6);
        check_published(b.direct_hemi(from_back, kT), c.tb, 6);
        check_published(b.direct_hemi(from_front, kR), c.rf, 6);
        check_published(b.direct_hemi(from_back, kR), c.rb, 6);
    }
    // diffuse_diffuse (photopic; MANIFEST table and JSON).
    BsdfDocument doc;
    if (load("xml/wincalc_SquareSlat_genBSDF_klems.xml", doc)) {
        const Bsdf b(doc);
        check_published(b.hemi_hemi(BlockDirection::TransmissionFront), 0.19011247429513742, 6);
        check_published(b.hemi_hemi(BlockDirection::ReflectionFront), 0.6246765854181467, 6);
        check_published(b.hemi_hemi(BlockDirection::TransmissionBack), 0.1920981976327385, 6);
        check_published(b.hemi_hemi(BlockDirection::ReflectionBack), 0.6218487458582019, 6);
        const Bsdf s(doc, Spectrum::Solar);
        check_published(s.hemi_hemi(BlockDirection::TransmissionFront), 0.19169548739528608, 6);
        check_published(s.hemi_hemi(BlockDirection::ReflectionBack), 0.5826148099190743, 6);
    }
    if (load("xml/wincalc_cgdb14060_roller_klems.xml", doc)) {
        const Bsdf b(doc);
        check_published(b.hemi_hemi(BlockDirection::TransmissionFront), 0.246313677036473, 6);
        check_published(b.hemi_hemi(BlockDirection::ReflectionFront), 0.4532441138435426, 6);
        check_published(b.hemi_hemi(BlockDirection::TransmissionBack), 0.24673804723626364, 6);
        check_published(b.hemi_hemi(BlockDirection::ReflectionBack), 0.46657226487345993, 6);
    }
}

// published_reference_values.json: WinCalc direct_direct, direct_diffuse and
// diffuse_diffuse for every side, angle and band. direct_direct is the diagonal
// entry (straight through, or the mirror direction) times its lambda;
// direct_diffuse = direct_hemispherical - direct_direct.
TEST_CASE("bsdf: WinCalc direct-direct, direct-diffuse and diffuse-diffuse, every published value") {
    struct Parts {
        double dd, ddiff, hh;
    };
    struct Case {
        const char* file;
        Spectrum spectrum;
        int patch;
        Parts tf, tb, rf, rb;  // WINDOW front = -Z (XML Front), back = +Z
    };
    const Case cases[] = {
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Visible, 0, {0.13045978664615862, 0.18001920799200075, 0.19011247429513742}, {0.12107100233275557, 0.18495050662628237, 0.1920981976327385}, {0.0032502189612303896, 0.5311925690636623, 0.6246765854181467}, {0.0030237980335798046, 0.5238910527871594, 0.6218487458582019}},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Solar, 0, {0.13065093669152975, 0.18056937572786222, 0.19169548739528608}, {0.12080563547825776, 0.18470655056745475, 0.1935066357183998}, {0.0028223387722785625, 0.4940076473053314, 0.5851346330438392}, {0.002476812991138937, 0.4859623284976323, 0.5826148099190743}},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Visible, 7, {0.0025234634544103384, 0.1865656866783044, 0.19011247429513742}, {0.002585898749912584, 0.1938390243605589, 0.1920981976327385}, {0.0037501525848683583, 0.5992735323238879, 0.6246765854181467}, {0.003955347104789447, 0.5941597811509336, 0.6218487458582019}},
        {"xml/wincalc_SquareSlat_genBSDF_klems.xml", Spectrum::Solar, 7, {0.0026650098901231252, 0.18665009499421004, 0.19169548739528608}, {0.002695796064969207, 0.19433262821997963, 0.1935066357183998}, {0.0037208357501853813, 0.561117254349561, 0.5851346330438392}, {0.0036271011769229526, 0.5556445203088689, 0.5826148099190743}},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Visible, 0, {0.0036984073510075354, 0.3143044685095546, 0.246313677036473}, {0.0038853573454441584, 0.3145757109088763, 0.24673804723626364}, {2.551053664191314e-05, 0.4013202773031667, 0.4532441138435426}, {0.0011467332247463533, 0.412173091004728, 0.46657226487345993}},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Solar, 0, {0.005358382027164206, 0.33620963055125785, 0.2683154195443802}, {0.006467195473871267, 0.3358323853751916, 0.26900517271855545}, {5.965981441046103e-05, 0.3990256289594876, 0.45114962900638467}, {0.0022473136170647733, 0.40925801464421235, 0.4657123356797392}},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Visible, 7, {0.0035703100134758217, 0.311655474547129, 0.246313677036473}, {0.0037507823020811173, 0.31193300055878215, 0.24673804723626364}, {2.9410126121902064e-05, 0.4033481978355213, 0.4532441138435426}, {0.001202759876373109, 0.4142028949879392, 0.46657226487345993}},
        {"xml/wincalc_cgdb14060_roller_klems.xml", Spectrum::Solar, 7, {0.005172800382793643, 0.3335987390865076, 0.2683154195443802}, {0.0062432030301883224, 0.3332619659487702, 0.26900517271855545}, {6.677334741237563e-05, 0.4010562695370344, 0.45114962900638467}, {0.0023371138051526087, 0.4112904310004776, 0.4657123356797392}},
    };
    const KlemsBasis& B = KlemsBasis::full();
    for (const Case& c : cases) {
        BsdfDocument doc;
        if (!load(c.file, doc)) continue;
        CAPTURE(c.file);
        CAPTURE(c.patch);
        const Bsdf b(doc, c.spectrum);
        const double lam = B.lambda(c.patch);
        const Vec3 front = B.patch_center(KlemsForm::BackIncident, c.patch);
        const Vec3 back = B.patch_center(KlemsForm::FrontIncident, c.patch);
        const auto mirror = [](Vec3 v) { return Vec3{-v.x, -v.y, v.z}; };
        struct Check {
            const Parts& p;
            Vec3 in, out;
            unsigned flags;
            BlockDirection d;
        };
        const Check checks[] = {{c.tf, front, -front, kT, BlockDirection::TransmissionFront},
                                {c.tb, back, -back, kT, BlockDirection::TransmissionBack},
                                {c.rf, front, mirror(front), kR, BlockDirection::ReflectionFront},
                                {c.rb, back, mirror(back), kR, BlockDirection::ReflectionBack}};
        for (const Check& k : checks) {
            const double dd = b.eval(k.in, k.out) * lam;
            check_published(dd, k.p.dd, 6);
            check_published(b.direct_hemi(k.in, k.flags) - dd, k.p.ddiff, 6);
            check_published(b.hemi_hemi(k.d), k.p.hh, 6);
        }
    }
}

TEST_CASE("bsdf: WinCalc direct-direct = diagonal entry x lambda") {
    BsdfDocument doc;
    if (!load("xml/wincalc_SquareSlat_genBSDF_klems.xml", doc)) return;
    const Bsdf b(doc);
    const KlemsBasis& B = KlemsBasis::full();
    // SquareSlat photopic Tf direct_direct at theta=0: 0.130460 (MANIFEST).
    const Vec3 in = B.patch_center(KlemsForm::BackIncident, 0);
    check_published(b.eval(in, -in) * B.lambda(0), 0.13045978664615862, 6);
    const Vec3 in7 = B.patch_center(KlemsForm::BackIncident, 7);
    check_published(b.eval(in7, -in7) * B.lambda(7), 0.0025234634544103384, 6);
}

TEST_CASE("bsdf: radbsdf direct_hemi and queries (Klems, blinds)") {
    BsdfDocument doc;
    if (!load("xml-quirks/radbsdf_test_blinds_kf_recoverline.xml", doc)) return;
    const Bsdf b(doc);
    const unsigned T = kSampleT | kSampleS | kSampleD, R = kSampleR | kSampleS | kSampleD;
    // assertAlmostEqual(places=5).
    check_published(b.direct_hemi(vec(0, 0), T), 0.86138, 5);
    check_published(b.direct_hemi(vec(10, 270), T), 0.78790, 5);
    check_published(b.direct_hemi(vec(30, 270), T), 0.51824, 5);
    check_published(b.direct_hemi(vec(60, 90), T), 0.10589, 5);
    check_published(b.direct_hemi(vec(60, 270), T), 0.29852, 5);
    check_published(b.direct_hemi(vec(0, 0), kSampleAll), 0.88811, 5);
    check_published(b.direct_hemi(vec(10, 270), kSampleAll), 0.81932, 5);
    check_published(b.direct_hemi(vec(30, 270), kSampleAll), 0.56807, 5);
    check_published(b.direct_hemi(vec(60, 270), kSampleAll), 0.36459, 5);
    check_published(b.direct_hemi(vec(30, 270), R), 0.049825, 5);
    check_published(b.direct_hemi(vec(30, 270), kSampleT | kSampleS), 0.51824, 5);
    check_published(b.direct_hemi(vec(30, 270), kSampleT | kSampleD), 0.0, 5);
    check_published(b.direct_hemi(vec(30, 270), kSampleR | kSampleS), 0.049825, 5);
    check_published(b.direct_hemi(vec(30, 270), kSampleR | kSampleD), 0.0, 5);
    // places=3. radbsdf reports what libBSDF's SDevalBSDF returns: the stored
    // entries (3.465e+01 and 1.427e+01 in the file) scaled by its
    // position-specific factor (radiance_perturbation.h).
    check_published(b.eval_radiance(vec(0, 0), vec(180, 360)), 34.6515, 3);
    check_published(b.eval_radiance(vec(30, 270), vec(150, 90)), 14.2698, 3);
    // eval() gives the stored entries themselves (klems.md §9, no interpolation).
    CHECK(b.eval(vec(0, 0), vec(180, 360)) == doctest::Approx(34.65).epsilon(1e-12));
    CHECK(b.eval(vec(30, 270), vec(150, 90)) == doctest::Approx(14.27).epsilon(1e-12));
    // The patch pair, not the direction within it, sets the factor.
    CHECK(b.eval_radiance(vec(2, 0), vec(177, 90)) == b.eval_radiance(vec(0, 0), vec(180, 360)));
}

// eval_radiance against a literal transcription of libBSDF's matrix rule
// (radiance_perturbation.h, bsdf_m.c's subtract_min and mBSDF_color): the
// Lambertian minimum over the perturbed single-precision entries, subtracted in
// single precision, then the factor of (incident i, exiting o).
TEST_CASE("bsdf: eval_radiance of Klems files follows libBSDF's rule at every patch pair") {
    const BsdfDocument doc = read_bsdf_document(testdata::local("frads_blinds30_klems.xml"));
    const Bsdf b(doc);
    int extracted = 0;
    for (const DataBlock& blk : doc.blocks) {
        const KlemsMatrix& m = blk.matrix();
        const int ni = m.incident.size(), no = m.exiting.size();
        float minp = std::numeric_limits<float>::max();
        for (int i = 0; i < ni; ++i)
            for (int o = 0; o < no; ++o) {
                const double k = 1 + 6e-4 * (std::fmod(2.0 * ni / (i + 0.22545) + 4.0 * no / (o + 0.70281), 1.0) - 0.5);
                minp = std::min(minp, float(double(float(m.at(o, i))) * k));
            }
        const bool ext = minp > 0.01 / kPi;
        extracted += ext;
        const KlemsForm fi = klems_incident_form(incident_side(blk.direction));
        const KlemsForm fo = klems_exiting_form(exiting_side(blk.direction));
        long same = 0, swapped_same = 0, n = 0;
        for (int i = 0; i < ni; i += 3)
            for (int o = 1; o < no; o += 4) {
                auto expect = [&](int ii, int oo) {
                    const double k =
                        1 + 6e-4 * (std::fmod(2.0 * ni / (ii + 0.22545) + 4.0 * no / (oo + 0.70281), 1.0) - 0.5);
                    const float lobe = ext ? float(float(m.at(o, i)) - minp) : float(m.at(o, i));
                    return (ext ? kPi * double(minp) * kInvPi : 0.0) + double(float(double(lobe) * k));
                };
                const double got = b.eval_radiance(m.incident.patch_center(fi, i), m.exiting.patch_center(fo, o));
                ++n;
                same += got == expect(i, o);
                swapped_same += i != o && got == expect(o, i);
            }
        CAPTURE(direction_name(blk.direction));
        CHECK(same == n);
        CHECK(swapped_same < n / 10);  // the index roles matter
    }
    CHECK(extracted == 1);  // Reflection Back has a Lambertian part, Transmission Back none
}

// At grazing incidence a rank-3 x_in = (0.5 - 1e-6) - sin(theta)/2 falls below
// 0: the lookup clamps to the first cell, libBSDF's corner is one cell lower.
TEST_CASE("bsdf: eval_radiance of a rank-3 tree at grazing incidence uses libBSDF's corner") {
    const BsdfDocument doc = read_bsdf_document(testdata::local("pyradiance_blindsT3_tt3_recoverline.xml"));
    const Bsdf b(doc);
    const DataBlock* blk = doc.find(BlockDirection::TransmissionBack, Spectrum::Visible);
    REQUIRE(blk);
    const Vec3 in = direction_from_angles(89.99 * kPi / 180, 0.3, 1), out = direction_from_angles(2.3, 1.0, 1);
    const TreePoint p = tree_coords(3, in, out);
    REQUIRE(p[0] < 0);
    TreeCell c = blk->tree().lookup_cell(p);
    CHECK(c.lo[0] == 0.0);
    const double clamped = radiance_tree_factor(3, c.lo);
    c.lo[0] = -c.edge;
    const double lobe = b.eval_radiance(in, out) - b.lambertian_transmittance(1) * kInvPi;
    const double stored = c.value - b.lambertian(BlockDirection::TransmissionBack) * kInvPi;
    REQUIRE(stored > 0);
    CHECK(lobe == doctest::Approx(radiance_perturb(stored, radiance_tree_factor(3, c.lo))).epsilon(1e-7));
    CHECK(radiance_tree_factor(3, c.lo) != clamped);
}

TEST_CASE("bsdf: pyradiance TT3 direct_hemi, size and query") {
    BsdfDocument doc;
    if (!load("xml/pyradiance_t3_tt3.xml", doc)) return;
    const Bsdf b(doc);
    check_published(b.direct_hemi(vec(30, 0), kSampleAll & ~kSampleR), 0.07645609, 8);
    check_published(b.resolution(vec(30, 0)).min, 7.6699e-4, 8);
    // assertAlmostEqual's default places=7. The leaf holding this pair is
    // 4.9967117 in the file (its neighbour across the zipper boundary is 29.1);
    // pyradiance reports it scaled by libBSDF's position-specific factor
    // (radiance_perturbation.h), in single precision.
    check_published(b.eval_radiance(vec(0, 0), vec(180, 0)), 4.9971852, 7);
    CHECK(b.eval(vec(0, 0), vec(180, 0)) == doctest::Approx(4.9967117).epsilon(1e-7));
}

TEST_CASE("bsdf: Ignis constant tree transmits 0.8 everywhere") {
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_trans_tt4.xml"));
    // 0.8/pi is extracted as a Lambertian part, copied to the other side.
    CHECK(b.component(BlockDirection::TransmissionBack) == nullptr);
    CHECK(b.lambertian(BlockDirection::TransmissionBack) == doctest::Approx(0.8).epsilon(1e-8));
    for (double t : {0.0, 15.0, 45.0, 75.0, 89.0})
        for (int side : {1, -1}) {
            CHECK(b.direct_hemi(vec(t, 33, side), kT) == doctest::Approx(0.8).epsilon(1e-8));
            CHECK(b.direct_hemi(vec(t, 33, side), kR) == 0.0);
            CHECK(b.eval(vec(t, 33, side), vec(40, 100, -side)) == doctest::Approx(0.254647909).epsilon(1e-8));
        }
    CHECK(b.hemi_hemi(BlockDirection::TransmissionBack) == doctest::Approx(0.8).epsilon(1e-8));
    CHECK(b.hemi_hemi(BlockDirection::TransmissionFront) == doctest::Approx(0.8).epsilon(1e-8));
}

// MANIFEST [derived] dh0 / hh values, 6 decimals (testBSDF: 2).
TEST_CASE("bsdf: MANIFEST normal-incidence and hemispherical values of every file") {
    using D = BlockDirection;
    struct Row {
        const char* file;
        D d;
        Spectrum s;
        double dh0, hh;
        int decimals;
    };
    const Spectrum V = Spectrum::Visible;
    const Row rows[] = {
        {"xml/radiance_sawtooth_klems.xml", D::ReflectionBack, V, 0.621678, 0.655982, 6},
        {"xml/pyradiance_metalGrate_klems.xml", D::TransmissionBack, V, 0.780667, 0.485053, 6},
        {"xml/pyradiance_metalGrate_klems.xml", D::ReflectionBack, V, 0.066066, 0.128826, 6},
        {"xml/pyradiance_metalGrate_klems.xml", D::TransmissionFront, V, 0.780091, 0.483838, 6},
        {"xml/pyradiance_metalGrate_klems.xml", D::ReflectionFront, V, 0.075547, 0.137094, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::TransmissionFront, V, 0.897408, 0.819324, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::TransmissionBack, V, 0.897408, 0.819324, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::ReflectionFront, V, 0.082235, 0.157625, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::ReflectionBack, V, 0.082235, 0.157625, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::TransmissionFront, Spectrum::Solar, 0.831249, 0.750402, 6},
        {"xml/pyradiance_clear_window6_klems.xml", D::ReflectionBack, Spectrum::Solar, 0.074562, 0.145749, 6},
        {"xml/pyradiance_ven45_window6_klems.xml", D::TransmissionFront, V, 0.199678, 0.292426, 6},
        {"xml/pyradiance_ven45_window6_klems.xml", D::TransmissionBack, V, 0.172983, 0.292426, 6},
        {"xml/pyradiance_ven45_window6_klems.xml", D::ReflectionFront, V, 0.388635, 0.399225, 6},
        {"xml/pyradiance_ven45_window6_klems.xml", D::ReflectionBack, V, 0.403929, 0.356582, 6},
        {"xml/frads_klems_aniso_high.xml", D::TransmissionFront, V, 0.017876, 0.010002, 6},
        {"xml/frads_klems_aniso_high.xml", D::TransmissionBack, V, 0.010671, 0.009862, 6},
        {"xml/frads_klems_aniso_high.xml", D::ReflectionFront, V, 0.400618, 0.438301, 6},
        {"xml/frads_klems_aniso_high.xml", D::ReflectionBack, V, 0.217820, 0.241656, 6},
        {"xml/frads_blinds30_klems.xml", D::TransmissionBack, V, 0.366531, 0.280808, 6},
        {"xml/frads_blinds30_klems.xml", D::ReflectionBack, V, 0.236842, 0.271171, 6},
        {"xml/wincalc_shade_full_fener_klems.xml", D::TransmissionFront, V, 0.109938, 0.105890, 6},
        {"xml/wincalc_shade_full_fener_klems.xml", D::TransmissionBack, V, 0.109938, 0.105890, 6},
        {"xml/wincalc_shade_full_fener_klems.xml", D::ReflectionFront, V, 0.399992, 0.399997, 6},
        {"xml/wincalc_shade_full_fener_klems.xml", D::ReflectionBack, V, 0.399992, 0.399997, 6},
        {"xml/ignis_simple_tensor_d2_trans_tt4.xml", D::TransmissionBack, V, 0.200000, 0.100000, 6},
        {"xml/ignis_simple_tensor_d3_refl_tt4.xml", D::ReflectionFront, V, 0.314159, 0.273908, 6},
        {"xml/ignis_simple_tensor_d3_refl_tt4.xml", D::ReflectionBack, V, 0.314159, 0.273908, 6},
        {"xml/ignis_blinds_20deg_t45_tt4.xml", D::TransmissionBack, V, 0.536055, 0.325599, 6},
        {"xml/ignis_blinds_20deg_t45_tt4.xml", D::ReflectionBack, V, 0.186604, 0.260695, 6},
        {"xml/ignis_blinds_20deg_t45_tt4.xml", D::ReflectionFront, V, 0.170386, 0.210518, 6},
        {"xml/pyradiance_t3_tt3.xml", D::TransmissionBack, V, 0.094810, 0.060414, 6},
        {"xml/pyradiance_t3_tt3.xml", D::ReflectionBack, V, 0.387659, 0.438977, 6},
        {"xml/ignis_simple_tensor_d3_t3_refl_tt3.xml", D::ReflectionFront, V, 0.121737, 0.109956, 6},
        {"xml/ignis_simple_tensor_d3_t3_refl_tt3.xml", D::ReflectionBack, V, 0.137445, 0.113883, 6},
        {"xml/radiance_testBSDF_tt3.xml", D::ReflectionBack, V, 68.98, 80.19, 2},
        {"xml-quirks/pyradiance_blinds_klems_recoverline.xml", D::TransmissionBack, V, 0.352412, 0.208360, 6},
        {"xml-quirks/pyradiance_blinds_klems_recoverline.xml", D::TransmissionFront, V, 0.343107, 0.208312, 6},
        {"xml-quirks/pyradiance_blinds_klems_recoverline.xml", D::ReflectionBack, V, 0.094161, 0.157566, 6},
        {"xml-quirks/pyradiance_blinds_klems_recoverline.xml", D::ReflectionFront, V, 0.142879, 0.179971, 6},
        {"xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml", D::TransmissionBack, V, 0.353127, 0.300748, 6},
        {"xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml", D::TransmissionFront, V, 0.345455, 0.297263, 6},
        {"xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml", D::ReflectionBack, V, 0.094090, 0.145681, 6},
        {"xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml", D::ReflectionFront, V, 0.148229, 0.176050, 6},
    };
    for (const Row& r : rows) {
        BsdfDocument doc;
        if (!load(r.file, doc)) continue;
        CAPTURE(r.file);
        CAPTURE(direction_name(r.d));
        const Bsdf b(doc, r.s);
        const Vec3 normal{0, 0, double(incident_side(r.d))};
        check_published(b.direct_hemi(normal, is_transmission(r.d) ? kT : kR), r.dh0, r.decimals);
        check_published(b.hemi_hemi(r.d), r.hh, r.decimals);
    }
    // Solar TF/TB of ven45 at normal incidence.
    BsdfDocument doc;
    if (load("xml/pyradiance_ven45_window6_klems.xml", doc)) {
        const Bsdf s(doc, Spectrum::Solar);
        check_published(s.direct_hemi({0, 0, -1}, kT), 0.183419, 6);
        check_published(s.direct_hemi({0, 0, 1}, kT), 0.157879, 6);
    }
}

// ------------------------------------------------------------ evaluation rules

TEST_CASE("bsdf: tree lookup test vectors and reciprocity swap (tensor-tree.md 13)") {
    // d2: children 7 and 12 of the root hold 0.8/pi; child c covers the half
    // (c >> d) & 1 of dimension d.
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_d2_trans_tt4.xml"));
    const BsdfComponent* tf = b.component(BlockDirection::TransmissionBack);
    REQUIRE(tf);
    // Child 7 = p0, p1, p2 upper, p3 lower: propagation -i in (+x,+y), exiting (+x, -y).
    const Vec3 in = -exiting_from_square({0.75, 0.75}, -1);  // points back to +Z
    const Vec3 out = exiting_from_square({0.75, 0.25}, -1);
    CHECK(in.z > 0);
    CHECK(b.eval(in, out) == doctest::Approx(0.8 / kPi));
    CHECK(b.eval(in, exiting_from_square({0.25, 0.25}, -1)) == 0.0);
    // The reversed pair is answered by reciprocity with the same component.
    CHECK(b.eval(out, in) == doctest::Approx(0.8 / kPi));
    CHECK(b.resolution(in, out) == doctest::Approx(kPi / 4));
}

TEST_CASE("bsdf: TT3 cannot be integrated from its non-native side") {
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_d3_t3_refl_tt3.xml"));
    // Reflection components answer only on their side.
    CHECK(b.direct_hemi(vec(0, 0, 1), kR) == doctest::Approx(0.137445).epsilon(1e-5));
    CHECK(b.direct_hemi(vec(0, 0, -1), kR) == doctest::Approx(0.121737).epsilon(1e-5));
    CHECK(b.eval(vec(20, 0, 1), vec(20, 0, -1)) == 0.0);  // no transmission
}


TEST_CASE("bsdf: Lambertian extraction rules") {
    // d3_refl: minimum 0.01 (> 0.01/pi) extracted from both reflection trees.
    const Bsdf b = Bsdf::load(testdata::local("ignis_simple_tensor_d3_refl_tt4.xml"));
    CHECK(b.lambertian(BlockDirection::ReflectionBack) == doctest::Approx(0.01 * kPi));
    CHECK(b.lambertian_reflectance(1) == doctest::Approx(0.01 * kPi));
    CHECK(b.component(BlockDirection::TransmissionBack) == nullptr);  // { 0 } dropped
    // Sawtooth: a Klems minimum of 0 extracts nothing.
    const Bsdf s = Bsdf::load(testdata::local("radiance_sawtooth_klems.xml"));
    CHECK(s.lambertian(BlockDirection::ReflectionBack) == 0.0);
    CHECK(s.resolution(vec(0, 0)).min == doctest::Approx(KlemsBasis::full().min_lambda()));
}

TEST_CASE("bsdf: colour from CIE-X/Z matrices and CIE-u/v trees") {
    const KlemsBasis& Q = KlemsBasis::quarter();
    BsdfDocument doc;
    doc.structure = DataStructure::Columns;
    auto block = [&](Spectrum s, double scale) {
        DataBlock b;
        b.direction = BlockDirection::TransmissionFront;
        b.spectrum = s;
        KlemsMatrix m{Q, Q, std::vector<double>(41 * 41, 0.0)};
        for (int p = 0; p < 41; ++p) m.at(p, p) = scale / Q.lambda(p);
        b.data = m;
        return b;
    };
    doc.blocks = {block(Spectrum::Visible, 0.5), block(Spectrum::CieX, 1.0), block(Spectrum::CieZ, 0.25)};
    const Bsdf b(doc);
    CHECK(b.has_colour());
    const Vec3 in = vec(20, 30, -1);
    const Xyz c = b.eval_xyz(in, -in);
    CHECK(c.Y == doctest::Approx(b.eval(in, -in)));
    CHECK(c.X == doctest::Approx(2 * c.Y));
    CHECK(c.Z == doctest::Approx(0.5 * c.Y));
    // Reciprocity: the same block answers from the other side.
    CHECK(b.eval_xyz(-in, in).X == doctest::Approx(c.X));
    // Resampling keeps the colour: CIE-X and CIE-Z blocks beside each Y block.
    for (auto method : {KlemsConversion::Method::Importance, KlemsConversion::Method::Uniform}) {
        KlemsConversion kc;
        kc.basis = KlemsKind::Quarter;
        kc.samples = 8;
        kc.method = method;
        const BsdfDocument kd = b.to_klems(kc);
        REQUIRE(kd.blocks.size() == 3);  // Transmission Front: Y, X, Z (no tf: klems.md §11)
        CHECK(kd.blocks[1].spectrum == Spectrum::CieX);
        CHECK(kd.blocks[2].spectrum == Spectrum::CieZ);
        const Bsdf k(kd);
        CHECK(k.has_colour());
        const Vec3 ni = Q.patch_center(KlemsForm::BackIncident, 12);
        const Xyz kcxyz = k.eval_xyz(ni, -ni);
        CHECK(kcxyz.Y == doctest::Approx(0.5 / Q.lambda(12)).epsilon(1e-6).scale(0));
        CHECK(kcxyz.X == doctest::Approx(2 * kcxyz.Y).epsilon(1e-9));
        CHECK(kcxyz.Z == doctest::Approx(0.5 * kcxyz.Y).epsilon(1e-9));
    }

    BsdfDocument t;
    t.structure = DataStructure::TensorTree4;
    DataBlock y, u, v;
    y.direction = u.direction = v.direction = BlockDirection::ReflectionBack;
    y.spectrum = Spectrum::Visible;
    u.spectrum = Spectrum::CieU;
    v.spectrum = Spectrum::CieV;
    y.data = TensorTree::constant(4, 0.2f);
    u.data = TensorTree::constant(4, 0.2f);
    v.data = TensorTree::constant(4, 0.5f);
    t.blocks = {y, u, v};
    const Bsdf tb(t);
    const Xyz tc = tb.eval_xyz(vec(10, 0, 1), vec(40, 90, 1));
    const double den = 6 * 0.2 - 16 * 0.5 + 12, x = 9 * 0.2 / den, yy = 4 * 0.5 / den;
    // The constant tree becomes Lambertian; the 4-digit sharp-RGB matrices leave
    // a 6e-5 residual, which is dropped (max hemispherical value <= 0.001).
    CHECK(tc.Y == doctest::Approx(0.2).epsilon(1e-4));
    CHECK(tc.X / (tc.X + tc.Y + tc.Z) == doctest::Approx(x).epsilon(1e-6));
    CHECK(tc.Y / (tc.X + tc.Y + tc.Z) == doctest::Approx(yy).epsilon(1e-6));
    // Grey files: equal-energy white.
    const Bsdf g = Bsdf::load(testdata::local("radiance_sawtooth_klems.xml"));
    const Xyz gc = g.eval_xyz(vec(0, 0), vec(30, 0));
    CHECK(!g.has_colour());
    CHECK(gc.X == gc.Y);
    CHECK(gc.Z == gc.Y);
}

TEST_CASE("bsdf: coloured Lambertian extraction takes the per-channel minima (klems.md 8)") {
    const KlemsBasis& Q = KlemsBasis::quarter();
    BsdfDocument doc;
    doc.structure = DataStructure::Columns;
    auto block = [&](Spectrum s) {
        DataBlock b;
        b.direction = BlockDirection::ReflectionBack;
        b.spectrum = s;
        KlemsMatrix m{Q, Q, std::vector<double>(41 * 41, 0.1)};
        // Half the entries neutral (X = Y = Z), half bluish (X = 0.5 Y, Z = 2 Y).
        for (std::size_t k = 0; k < m.values.size(); k += 2)
            m.values[k] = s == Spectrum::CieX ? 0.05 : s == Spectrum::CieZ ? 0.2 : 0.1;
        b.data = m;
        return b;
    };
    doc.blocks = {block(Spectrum::Visible)};
    const double grey = Bsdf(doc).lambertian(BlockDirection::ReflectionBack);
    CHECK(grey == doctest::Approx(0.1 * kPi));
    doc.blocks = {block(Spectrum::Visible), block(Spectrum::CieX), block(Spectrum::CieZ)};
    const Bsdf c(doc);
    const double lam = c.lambertian(BlockDirection::ReflectionBack);
    // Sharp-RGB shares (klems.md §8): neutral (0.1, 0.1, 0.1) -> (0.037910,
    // 0.057684, 0.004400), bluish (0.05, 0.1, 0.2) -> (0.007381, 0.083871,
    // 0.008743); the channel minima sum to 0.069465.
    CHECK(lam == doctest::Approx(kPi * 0.0694653).epsilon(1e-5).scale(0));
    CHECK(lam < 0.95 * grey);  // the two colours share less than either's Y
    // The totals do not depend on the split.
    CHECK(c.direct_hemi(vec(20, 10, 1)) == doctest::Approx(0.1 * kPi).epsilon(1e-9));
    CHECK(c.eval(vec(20, 10, 1), vec(50, 100, 1)) == doctest::Approx(0.1).epsilon(1e-9));
}
