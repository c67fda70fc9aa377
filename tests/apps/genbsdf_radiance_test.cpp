// genbsdf against Radiance's files: frads and pyradiance Klems, genBSDF's -st (issue 27), clear glass (issue 24).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "genbsdf_helpers.h"
#include "run_tool.h"

using testing::run_tool;
using namespace bsdf;
using namespace genbsdf_test;

namespace {

void compare_with_radiance(const std::string& ours, const std::string& reference, bool both) {
    const BsdfDocument a = read_bsdf_document(ours), r = read_bsdf_document(reference);
    std::vector<BlockDirection> dirs{BlockDirection::TransmissionBack, BlockDirection::ReflectionBack};
    if (both) {
        dirs.push_back(BlockDirection::TransmissionFront);
        dirs.push_back(BlockDirection::ReflectionFront);
    }
    for (BlockDirection d : dirs) {
        const KlemsTotals x = klems_totals(a, d), y = klems_totals(r, d);
        MESSAGE(reference << " " << direction_name(d) << ": normal " << x.normal << " vs Radiance " << y.normal
                          << ", hemispherical " << x.hemi << " vs " << y.hemi);
        // Normal incidence is one Klems patch: the metal grate's T there is 0.7894
        // +- 0.0008 over 6 seeds of ours against Radiance's single file's 0.7807
        // (its own noise unknown), so the bound for it is 0.012.
        CHECK(std::fabs(x.normal - y.normal) < 0.012);
        CHECK(std::fabs(x.hemi - y.hemi) < 0.01);
    }
}

}  // namespace

TEST_CASE("genbsdf: Klems against Radiance's frads blinds (normal and hemispherical T, R within 0.01)") {
    testing::TempDir dir;
    const std::string out = (dir / "blinds30.xml").string();
    // -dim and the unit of the reference's header; more samples than the
    // reference's -c 500 so that our own noise at normal incidence is small.
    const auto r = run_tool("genbsdf", "--quiet -o '" + out +
                                           "' -c 8000 +geom meter -dim -1.355 1.355 -0.855 0.855 "
                                           "-0.03165063509461097 0 '" +
                                           shared("geometry/frads_blinds30_embedded.mgf") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    compare_with_radiance(out, shared("xml/frads_blinds30_klems.xml"), false);
    check_readback(out);
}

TEST_CASE("genbsdf: Klems against Radiance's metal grate, both directions") {
    testing::TempDir dir;
    const std::string out = (dir / "grate.xml").string();
    const auto r = run_tool("genbsdf", "--quiet -o '" + out + "' +f +b -geom meter -c 10000 '" +
                                           shared("geometry/pyradiance_metalGrateSection.rad") + "'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    compare_with_radiance(out, shared("xml/pyradiance_metalGrate_klems.xml"), true);
    check_readback(out);
    // -geom: no geometry embedded; t/w/h from the bounding box.
    const std::string xml = testing::read_file(out);
    CHECK(xml.find("<Geometry></Geometry>") != std::string::npos);
    CHECK(xml.find("<Thickness unit=\"meter\">0.0381</Thickness>") != std::string::npos);
    CHECK(xml.find("<!-- Created by: genBSDF +f +b -geom meter -c 10000 ") != std::string::npos);  // no --quiet
}

namespace {
// F_rms of block d of a against b (bsdf::klems_relative_rms, as scripts/klems_rms prints it).
double klems_f_rms(const BsdfDocument& a, const BsdfDocument& b, BlockDirection d) {
    return klems_relative_rms(a.find(d, Spectrum::Visible)->matrix(), b.find(d, Spectrum::Visible)->matrix());
}
}  // namespace

TEST_CASE("genbsdf: glossy blinds and a trans fabric as Radiance's genBSDF traces them (-st 0.02; issue 27)") {
    // Radiance genBSDF files (../shared/data/reference, MANIFEST.md): the glossy
    // blinds (plastic 0.6, specular 0.03, roughness 0.05) at -c 2000 with
    // rcontrib's threshold 0.02, and at -c 500 with -r "-st 0.15". Ours at
    // -c 8000: with 0.02 the reflection matrix is within 0.05 of the first and
    // 0.24 from the second; -st 0.15 gives the reverse.
    testing::TempDir dir;
    const std::string blinds = shared("geometry/glossy_blinds_genblinds.rad");
    const BsdfDocument r02 = read_bsdf_document(shared("reference/radiance_genbsdf_glossy_blinds_c2000.xml"));
    const BsdfDocument r15 = read_bsdf_document(shared("reference/radiance_genbsdf_glossy_blinds_st015_c500.xml"));
    for (const char* st : {"", "-st 0.15"}) {
        CAPTURE(st);
        const std::string out = (dir / "glossy.xml").string();
        const std::string ropt = *st ? std::string(" -r '") + st + "'" : "";
        const auto r = run_tool("genbsdf", "--quiet -c 8000" + ropt + " -geom meter -dim -0.15 0.15 -0.15 0.15 -0.031 0 -o '" +
                                               out + "' '" + blinds + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const BsdfDocument ours = read_bsdf_document(out);
        const BsdfDocument& same = *st ? r15 : r02;
        const BsdfDocument& other = *st ? r02 : r15;
        for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack})
            CHECK(std::fabs(klems_totals(ours, d).hemi - klems_totals(same, d).hemi) < 0.002);
        const double f_same = klems_f_rms(ours, same, BlockDirection::ReflectionBack);
        const double f_other = klems_f_rms(ours, other, BlockDirection::ReflectionBack);
        MESSAGE("-st " << (*st ? "0.15" : "0.02") << ": F_rms of R " << f_same << " against its Radiance file, "
                       << f_other << " against the other threshold's");
        CHECK(f_same < (*st ? 0.10 : 0.08));  // Radiance's -c 500 file has noise of its own
        CHECK(f_other > 0.15);
        // The "Created by" comment records the -r string (the threshold).
        const std::string text = testing::read_file(out);
        const std::string created = text.substr(0, text.find("-->"));
        CHECK((created.find("-r -st 0.15") != std::string::npos) == bool(*st));
    }
    // trans 0.6 0.6 0.6 0.04 0.08 0.3 0.4: its transmitted rough part (Ts 0.115)
    // and its reflected one (0.04) are sampled lobes at 0.02. With the old
    // threshold the matrices were 0.758 (T) and 0.445 (R) from Radiance's.
    const std::string out = (dir / "fabric.xml").string();
    const auto f = run_tool("genbsdf", "--quiet -c 2000 -geom meter -dim -0.5 0.5 -0.5 0.5 -0.01 0 -o '" + out + "' '" +
                                           shared("geometry/trans_fabric_sheet.rad") + "'");
    REQUIRE_MESSAGE(f.status == 0, f.err);
    const BsdfDocument ours = read_bsdf_document(out);
    const BsdfDocument ref = read_bsdf_document(shared("reference/radiance_genbsdf_trans_fabric_c2000.xml"));
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack}) {
        CAPTURE(direction_name(d));
        CHECK(std::fabs(klems_totals(ours, d).hemi - klems_totals(ref, d).hemi) < 0.002);
        CHECK(klems_f_rms(ours, ref, d) < 0.15);
    }
}

TEST_CASE("genbsdf: a bad -st is refused before tracing, nothing written") {
    testing::TempDir dir;
    const std::string out = (dir / "x.xml").string();
    for (const char* bad : {"-st -1", "-st x", "-st nan", "-st"}) {
        CAPTURE(bad);
        const auto r = run_tool("genbsdf", std::string("--quiet -c 10 -r '") + bad + "' -o '" + out + "' '" +
                                               std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf'");
        CHECK(r.status != 0);
        CHECK(r.err.rfind("genbsdf: error: -r option -st", 0) == 0);
        CHECK(!std::filesystem::exists(out));
    }
}

TEST_CASE("genbsdf: models/clear_glass.rad at -c 200 gives every patch Radiance's Fresnel T and R (issue 24)") {
    // Radiance's glass of transmissivity 0.96 (mgf-subset.md §12.4), averaged over
    // each Klems patch uniformly in projected solid angle (cos^2 theta), as the
    // patch's photons sample it. Both branches of every glass event are traced
    // with their weights, so no photon tosses a coin; what is left is the
    // average over 210 directions of T(theta) across the patch.
    const auto fresnel = [](double c1, double& T, double& R) {
        const double n = 1.52, c2 = std::sqrt(1 - 1 / (n * n) + c1 * c1 / (n * n));
        const double rs = (c1 - n * c2) / (c1 + n * c2), rp = (1 / c1 - n / c2) / (1 / c1 + n / c2);
        const double Rs = rs * rs, Rp = rp * rp, t = std::pow(0.96, 1 / c2);
        T = 0.5 * (1 - Rs) * (1 - Rs) * t / (1 - Rs * Rs * t * t) + 0.5 * (1 - Rp) * (1 - Rp) * t / (1 - Rp * Rp * t * t);
        R = 0.5 * Rs * (1 + (1 - 2 * Rs) * t * t) / (1 - Rs * Rs * t * t) +
            0.5 * Rp * (1 + (1 - 2 * Rp) * t * t) / (1 - Rp * Rp * t * t);
    };
    testing::TempDir dir;
    const std::string out = (dir / "glass.xml").string();
    const auto r = run_tool("genbsdf", "--quiet -c 200 -o '" + out + "' '" + std::string(FASTBSDF_MODELS) + "/clear_glass.rad'");
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const BsdfDocument doc = read_bsdf_document(out);
    const KlemsMatrix& T = doc.find(BlockDirection::TransmissionBack, Spectrum::Visible)->matrix();
    const KlemsMatrix& R = doc.find(BlockDirection::ReflectionBack, Spectrum::Visible)->matrix();
    const KlemsBasis& kb = T.incident;
    double worst = 0;
    for (int i = 0; i < kb.size(); ++i) {
        double t = 0, rr = 0;
        for (int o = 0; o < kb.size(); ++o) {
            t += T.at(o, i) * T.exiting.lambda(o);
            rr += R.at(o, i) * R.exiting.lambda(o);
        }
        const KlemsBand& band = kb.band(kb.band_of(i));
        const double a = std::cos(band.theta_hi * kPi / 180), b = std::cos(band.theta_lo * kPi / 180);
        double ft = 0, fr = 0;
        const int n = 4000;
        for (int k = 0; k < n; ++k) {
            double x, y;
            fresnel(std::max(0.001, std::sqrt(a * a + (b * b - a * a) * (k + 0.5) / n)), x, y);
            ft += x / n;
            fr += y / n;
        }
        CAPTURE(i);
        // The last band (75-90 degrees): T falls from 0.57 to 0 across it, like
        // cos theta, a square root of the sampled cos^2 theta, which the
        // photons' 26-point lattices per replicate average to about 0.0008
        // (the estimated sigma; 0.0018 at worst).
        const double tol = band.theta_hi > 89 ? 0.0025 : 0.001;
        CHECK(std::fabs(t - ft) < tol);
        CHECK(std::fabs(rr - fr) < tol);
        worst = std::max({worst, std::fabs(t - ft), std::fabs(rr - fr)});
        if (i == 0) {
            CHECK(std::fabs(t - 0.8814) < 2e-4);  // 0.8814 at 0 degrees, 0.88127 over the 5-degree cap
            CHECK(std::fabs(rr - 0.0786) < 2e-4);
        }
    }
    MESSAGE("clear glass -c 200: worst patch difference from Fresnel " << worst);
}
