// BSDF and aBSDF materials in genbsdf's scenes (issue 23): a BSDF surface gives
// back its own file, a Lambertian file gives what the equivalent trans gives, a
// two-layer system agrees with the Klems layer combination, pkgbsdf's proxy
// scenes trace as the geometry they stand for, and bad input gets one line.
#include <doctest/doctest.h>

#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>

#include "run_tool.h"

using testing::quote;
using testing::run_tool;
using testing::TempDir;
using testing::write_file;
using namespace bsdf;

namespace {

std::string data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/" + name; }

// A unit square at height z with material `mod`.
std::string square(const std::string& mod, const std::string& id, double z) {
    std::string s = mod + " polygon " + id + "\n0\n0\n12\n";
    for (auto [x, y] : {std::pair{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}})
        s += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
    return s;
}

std::string bsdf_material(const std::string& id, const std::string& file, const std::string& extra = "0") {
    return "void BSDF " + id + "\n6 0 " + file + " 0 1 0 .\n0\n" + extra + "\n";
}

// One incident cell's values from --error-report.
struct Cell {
    double T, T_sigma, R, R_sigma;
};

struct Run {
    BsdfDocument doc;
    std::vector<Cell> backward, forward;  // by incident cell
    std::string err;
};

Run genbsdf(const TempDir& dir, const std::string& args, const std::string& scene) {
    const auto xml = dir / "out.xml", json = dir / "err.json";
    const auto r = run_tool("genbsdf", args + " -n 2 -o " + quote(xml) + " --error-report " + quote(json) + " " + quote(scene));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    Run run{read_bsdf_document(xml.string()), {}, {}, r.err};
    const std::string rep = testing::read_file(json);
    const std::size_t fwd = rep.find("\"side\": \"forward\"");
    static const std::regex cell(
        "\"T\": ([-0-9.e+]+), \"T_sigma\": ([-0-9.e+]+), \"R\": ([-0-9.e+]+), \"R_sigma\": ([-0-9.e+]+)");
    for (auto it = std::sregex_iterator(rep.begin(), rep.end(), cell); it != std::sregex_iterator(); ++it) {
        const Cell c{std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])};
        (std::size_t(it->position()) > fwd ? run.forward : run.backward).push_back(c);
    }
    return run;
}

const KlemsMatrix& matrix(const BsdfDocument& d, BlockDirection b) {
    const DataBlock* blk = d.find(b, Spectrum::Visible);
    REQUIRE(blk != nullptr);
    REQUIRE(blk->is_matrix());
    return blk->matrix();
}

// Directional-hemispherical value of incident patch i: sum_o M[o][i] lambda_o.
double dh(const KlemsMatrix& m, int i) {
    double s = 0;
    for (int o = 0; o < m.exiting.size(); ++o) s += m.at(o, i) * m.exiting.lambda(o);
    return s;
}

// The directional-hemispherical values of every incident patch.
std::vector<double> dh_all(const KlemsMatrix& m) {
    std::vector<double> v;
    for (int i = 0; i < m.incident.size(); ++i) v.push_back(dh(m, i));
    return v;
}

double hemi(const KlemsMatrix& m) {
    double s = 0;
    for (int i = 0; i < m.incident.size(); ++i) s += dh(m, i) * m.incident.lambda(i);
    return s / kPi;
}

// Per-cell agreement of traced values with reference dh values: the RMS of the
// z scores and how many exceed 3 (for 145 normal deviates, 0.4 on average).
struct Agreement {
    double rms_z = 0;
    int beyond3 = 0;
};
Agreement agreement(const std::vector<Cell>& cells, const std::vector<double>& ref, bool T) {
    REQUIRE(cells.size() == ref.size());
    Agreement a;
    for (std::size_t i = 0; i < cells.size(); ++i) {
        const double v = T ? cells[i].T : cells[i].R, s = T ? cells[i].T_sigma : cells[i].R_sigma;
        const double z = (v - ref[i]) / std::max(s, 1e-4);
        a.rms_z += z * z;
        a.beyond3 += std::fabs(z) > 3;
    }
    a.rms_z = std::sqrt(a.rms_z / double(cells.size()));
    return a;
}

}  // namespace

TEST_CASE("genbsdf: a BSDF surface of a Lambertian file gives the equivalent trans material's file (issue 23)") {
    TempDir dir;
    // The TT4 constant tree (0.8/pi transmission) and a Klems constant made from it.
    const auto k = run_tool("bsdf2klems", "-n 4 -o " + quote(dir / "klems.xml") + " " +
                                              quote(data("bsdf/ignis_simple_tensor_trans_tt4.xml")));
    REQUIRE_MESSAGE(k.status == 0, k.err);
    write_file(dir / "trans.rad", "void trans diff\n0\n0\n7 0.8 0.8 0.8 0 0 1 0\n" + square("diff", "s", 0));
    const std::string args = "-c 200 +f +b -dim -0.5 0.5 -0.5 0.5 -0.01 0.01 --periodic xy";
    const Run ref = genbsdf(dir, args, (dir / "trans.rad").string());
    for (const std::string& file : {data("bsdf/ignis_simple_tensor_trans_tt4.xml"), (dir / "klems.xml").string()}) {
        CAPTURE(file);
        write_file(dir / "layer.rad", bsdf_material("diff", file) + square("diff", "s", 0));
        const Run got = genbsdf(dir, args, (dir / "layer.rad").string());
        for (BlockDirection b : {BlockDirection::TransmissionBack, BlockDirection::TransmissionFront,
                                 BlockDirection::ReflectionBack, BlockDirection::ReflectionFront}) {
            CAPTURE(int(b));
            const double a = hemi(matrix(got.doc, b)), e = hemi(matrix(ref.doc, b));
            const bool t = b == BlockDirection::TransmissionBack || b == BlockDirection::TransmissionFront;
            CHECK(std::fabs(a - (t ? 0.8 : 0.0)) < 2e-3);
            CHECK(std::fabs(a - e) <= 2e-4);  // within 3 sigma: the summaries' sigma rounds to 0.0000
        }
        for (std::size_t i = 0; i < ref.backward.size(); ++i) {
            CHECK(std::fabs(got.backward[i].T - ref.backward[i].T) <=
                  3 * std::hypot(got.backward[i].T_sigma, ref.backward[i].T_sigma) + 1e-9);
            CHECK(got.backward[i].R == 0);
        }
    }
}

TEST_CASE("genbsdf: a BSDF surface of a Klems blind and of a TensorTree4 gives back their dh and matrix (issue 23)") {
    TempDir dir;
    SUBCASE("Klems: the metal grate, four blocks") {
        const std::string file = data("bsdf/pyradiance_metalGrate_klems.xml");
        write_file(dir / "layer.rad", bsdf_material("grate", file) + square("grate", "s", 0));
        const Run got = genbsdf(dir, "-c 300 +f +b -dim -0.5 0.5 -0.5 0.5 -0.01 0.01 --periodic xy",
                                (dir / "layer.rad").string());
        const BsdfDocument ref = read_bsdf_document(file);
        struct Side {
            const std::vector<Cell>& cells;
            BlockDirection t, r;
        };
        for (const Side& s : {Side{got.backward, BlockDirection::TransmissionBack, BlockDirection::ReflectionBack},
                              Side{got.forward, BlockDirection::TransmissionFront, BlockDirection::ReflectionFront}}) {
            for (BlockDirection b : {s.t, s.r}) {
                CAPTURE(int(b));
                const KlemsMatrix& m = matrix(ref, b);
                const std::vector<double> want = dh_all(m);
                const Agreement a = agreement(s.cells, want, b == s.t);
                CHECK(a.rms_z < 1.25);
                CHECK(a.beyond3 <= 3);
                // The matrix within the noise --error-report states (F_rms).
                const KlemsMatrix& g = matrix(got.doc, b);
                double d2 = 0, r2 = 0;
                for (std::size_t j = 0; j < m.values.size(); ++j) {
                    d2 += (g.values[j] - m.values[j]) * (g.values[j] - m.values[j]);
                    r2 += m.values[j] * m.values[j];
                }
                const std::string name(direction_name(b));
                const std::smatch f = [&] {
                    std::smatch mm;
                    const std::string rep = got.err;
                    static const std::regex re("estimated error, ([A-Za-z ]+?) +F_rms ([0-9.]+)");
                    for (auto it = std::sregex_iterator(got.err.begin(), got.err.end(), re); it != std::sregex_iterator();
                         ++it)
                        if ((*it)[1] == name) mm = *it;
                    return mm;
                }();
                REQUIRE(f.size() == 3);
                const double stated = std::stod(f[2]);
                CHECK(std::sqrt(d2 / r2) == doctest::Approx(stated).epsilon(0.25));
            }
        }
    }
    SUBCASE("TensorTree4: reflection with structure, traced to Klems against bsdf2klems") {
        const std::string file = data("bsdf/ignis_simple_tensor_d3_refl_tt4.xml");
        const auto k = run_tool("bsdf2klems", "-n 128 -o " + quote(dir / "ref.xml") + " " + quote(file));
        REQUIRE_MESSAGE(k.status == 0, k.err);
        write_file(dir / "layer.rad", bsdf_material("t4", file) + square("t4", "s", 0));
        const Run got = genbsdf(dir, "-c 300 +f +b -dim -0.5 0.5 -0.5 0.5 -0.01 0.01 --periodic xy",
                                (dir / "layer.rad").string());
        const BsdfDocument ref = read_bsdf_document((dir / "ref.xml").string());
        for (auto [cells, b] : {std::pair{&got.backward, BlockDirection::ReflectionBack},
                                std::pair{&got.forward, BlockDirection::ReflectionFront}}) {
            CAPTURE(int(b));
            const KlemsMatrix& m = matrix(ref, b);
            const std::vector<double> want = dh_all(m);
            // The split's stratified children make a cell's sigma as small as 1.5e-4
            // here (R 0.25); measured: RMS z 1.08 and 1.16, 2 and 4 cells of 145
            // beyond 3 sigma, the largest differences 5e-4 (0.2 %).
            const Agreement a = agreement(*cells, want, false);
            CHECK(a.rms_z < 1.3);
            CHECK(a.beyond3 <= 6);
            CHECK(hemi(matrix(got.doc, b)) == doctest::Approx(0.273908).epsilon(0.01));
        }
    }
}

TEST_CASE("genbsdf: an aBSDF's through part keeps the file's transmission (issue 23)") {
    // The metal grate has a through peak at normal incidence: as aBSDF its
    // samples within the peak's cone go straight through. The bins they land in
    // are nearly always those of the sample (same seed: hemispherical values within 1e-4).
    TempDir dir;
    const std::string file = data("bsdf/pyradiance_metalGrate_klems.xml");
    write_file(dir / "b.rad", bsdf_material("m", file) + square("m", "s", 0));
    write_file(dir / "a.rad", "void aBSDF m\n5 " + file + " 0 1 0 .\n0\n0\n" + square("m", "s", 0));
    const std::string args = "-c 100 +f +b -dim -0.5 0.5 -0.5 0.5 -0.01 0.01 --periodic xy";
    const Run b = genbsdf(dir, args, (dir / "b.rad").string());
    const Run a = genbsdf(dir, args, (dir / "a.rad").string());
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::TransmissionFront,
                             BlockDirection::ReflectionBack, BlockDirection::ReflectionFront})
        CHECK(hemi(matrix(a.doc, d)) == doctest::Approx(hemi(matrix(b.doc, d))).epsilon(1e-4));
    CHECK(a.backward.front().T == doctest::Approx(0.78).epsilon(0.02));
}

TEST_CASE("genbsdf: two layers far apart agree with the Klems layer combination T2 (I - R1b R2f)^-1 T1 (issue 23)") {
    // Layer 1: the metal grate's Klems file at z = 0; layer 2: a Lambertian sheet
    // (rd 0.3, td 0.4) at z = -0.2, both infinite (--periodic xy).
    TempDir dir;
    const std::string file = data("bsdf/pyradiance_metalGrate_klems.xml");
    write_file(dir / "two.rad", bsdf_material("grate", file) + square("grate", "top", 0) +
                                    "void trans sheet\n0\n0\n7 0.7 0.7 0.7 0 0 0.5714285714285714 0\n" +
                                    square("sheet", "bottom", -0.2));
    const Run got = genbsdf(dir, "-c 300 +f +b -dim -0.5 0.5 -0.5 0.5 -0.25 0.01 --periodic xy",
                            (dir / "two.rad").string());
    const BsdfDocument ref = read_bsdf_document(file);
    const KlemsMatrix& T1d = matrix(ref, BlockDirection::TransmissionBack);
    const int n = T1d.incident.size();
    // Radiance transfer operators A = F Lambda (A[o][i] = F[o][i] lambda_i).
    using Mat = std::vector<double>;
    auto op = [&](const KlemsMatrix& m) {
        Mat a(std::size_t(n) * n);
        for (int o = 0; o < n; ++o)
            for (int i = 0; i < n; ++i) a[std::size_t(o) * n + i] = m.at(o, i) * m.incident.lambda(i);
        return a;
    };
    auto constant = [&](double f) {
        Mat a(std::size_t(n) * n);
        for (int o = 0; o < n; ++o)
            for (int i = 0; i < n; ++i) a[std::size_t(o) * n + i] = f * T1d.incident.lambda(i);
        return a;
    };
    auto mul = [&](const Mat& a, const Mat& b) {
        Mat c(std::size_t(n) * n, 0.0);
        for (int o = 0; o < n; ++o)
            for (int k = 0; k < n; ++k) {
                const double x = a[std::size_t(o) * n + k];
                if (x == 0) continue;
                for (int i = 0; i < n; ++i) c[std::size_t(o) * n + i] += x * b[std::size_t(k) * n + i];
            }
        return c;
    };
    auto add = [&](Mat a, const Mat& b) {
        for (std::size_t k = 0; k < a.size(); ++k) a[k] += b[k];
        return a;
    };
    // (I - X)^-1 Y by the Neumann series (|X| <= 0.05 here).
    auto solve = [&](const Mat& X, const Mat& Y) {
        Mat sum = Y, term = Y;
        for (int k = 0; k < 12; ++k) sum = add(sum, term = mul(X, term));
        return sum;
    };
    const Mat T1 = op(T1d), R1t = op(matrix(ref, BlockDirection::ReflectionBack));
    const Mat T1u = op(matrix(ref, BlockDirection::TransmissionFront));
    const Mat R1b = op(matrix(ref, BlockDirection::ReflectionFront));
    const Mat T2 = constant(0.4 / kPi), R2 = constant(0.3 / kPi);
    const Mat down = solve(mul(R1b, R2), T1);  // (I - R1b R2)^-1 T1
    const Mat up = solve(mul(R2, R1b), T2);    // (I - R2 R1b)^-1 T2
    struct Want {
        BlockDirection b;
        Mat a;
        const std::vector<Cell>* cells;
        bool T;
    };
    const Want wants[] = {
        {BlockDirection::TransmissionBack, mul(T2, down), &got.backward, true},
        {BlockDirection::ReflectionBack, add(R1t, mul(T1u, mul(R2, down))), &got.backward, false},
        {BlockDirection::TransmissionFront, mul(T1u, up), &got.forward, true},
        {BlockDirection::ReflectionFront, add(R2, mul(T2, mul(R1b, up))), &got.forward, false},
    };
    for (const Want& w : wants) {
        CAPTURE(int(w.b));
        // Hemispherical: (1/pi) sum_o,i A[o][i] lambda_o; normal dh: sum_o A[o][0] lambda_o / lambda_0.
        double hh = 0, dh0 = 0;
        for (int o = 0; o < n; ++o) {
            for (int i = 0; i < n; ++i) hh += w.a[std::size_t(o) * n + i] * T1d.exiting.lambda(o);
            dh0 += w.a[std::size_t(o) * n] * T1d.exiting.lambda(o) / T1d.incident.lambda(0);
        }
        hh /= kPi;
        CHECK(std::fabs(hemi(matrix(got.doc, w.b)) - hh) < 0.005);
        const Cell& c = w.cells->front();
        CHECK(std::fabs((w.T ? c.T : c.R) - dh0) < 3 * (w.T ? c.T_sigma : c.R_sigma));
    }
}

TEST_CASE("genbsdf over pkgbsdf's proxy scenes gives the file back (issue 23)") {
    TempDir dir;
    const std::string blinds = std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf";
    SUBCASE("with geometry: unscattered photons pass the proxies, the geometry is traced") {
        const auto g = run_tool("genbsdf", "-c 100 +f +b -n 2 --seed 3 -o " + quote(dir / "blind.xml") + " " + quote(blinds));
        REQUIRE_MESSAGE(g.status == 0, g.err);
        const auto p = run_tool("pkgbsdf", "-s " + quote(dir / "blind.xml"));
        REQUIRE_MESSAGE(p.status == 0, p.err);
        REQUIRE(p.out.find("void BSDF m_blind_f") != std::string::npos);
        write_file(dir / "proxy.rad", p.out);
        const BsdfDocument ref = read_bsdf_document((dir / "blind.xml").string());
        const MaterialInfo& mi = ref.material;
        REQUIRE(mi.width.has_value());
        const double w = *mi.width / 2, h = *mi.height / 2, t = *mi.thickness;
        const std::string dim = "-dim " + std::to_string(-w) + " " + std::to_string(w) + " " + std::to_string(-h) + " " +
                                std::to_string(h) + " " + std::to_string(-t) + " 0";
        const Run got = genbsdf(dir, "-c 100 +f +b --seed 3 " + dim, (dir / "proxy.rad").string());
        for (BlockDirection b : {BlockDirection::TransmissionBack, BlockDirection::TransmissionFront,
                                 BlockDirection::ReflectionBack, BlockDirection::ReflectionFront}) {
            CAPTURE(int(b));
            CHECK(hemi(matrix(got.doc, b)) == doctest::Approx(hemi(matrix(ref, b))).epsilon(0).scale(0).epsilon(2e-3));
        }
    }
    SUBCASE("without geometry: the one proxy is the file") {
        const auto g = run_tool("genbsdf", "-c 100 +f +b -n 2 -geom meter -o " + quote(dir / "blind.xml") + " " + quote(blinds));
        REQUIRE_MESSAGE(g.status == 0, g.err);
        const auto p = run_tool("pkgbsdf", "-s " + quote(dir / "blind.xml"));
        REQUIRE_MESSAGE(p.status == 0, p.err);
        REQUIRE(p.out.find("6 0 blind.xml 0 1 0 .") != std::string::npos);
        write_file(dir / "proxy.rad", p.out);
        const BsdfDocument ref = read_bsdf_document((dir / "blind.xml").string());
        const double w = *ref.material.width / 2, h = *ref.material.height / 2;
        const Run got = genbsdf(dir,
                                "-c 200 +f +b --periodic xy -dim " + std::to_string(-w) + " " + std::to_string(w) + " " +
                                    std::to_string(-h) + " " + std::to_string(h) + " -0.01 0",
                                (dir / "proxy.rad").string());
        for (auto [cells, b, T] : {std::tuple{&got.backward, BlockDirection::TransmissionBack, true},
                                   std::tuple{&got.backward, BlockDirection::ReflectionBack, false},
                                   std::tuple{&got.forward, BlockDirection::TransmissionFront, true},
                                   std::tuple{&got.forward, BlockDirection::ReflectionFront, false}}) {
            CAPTURE(int(b));
            const KlemsMatrix& m = matrix(ref, b);
            const std::vector<double> want = dh_all(m);
            const Agreement a = agreement(*cells, want, T);
            CHECK(a.rms_z < 1.25);
            CHECK(a.beyond3 <= 3);
        }
    }
}

TEST_CASE("genbsdf: a proxy with a thickness scatters scattered photons and moves what it transmits past its geometry (issue 23)") {
    // A Lambertian diffuser (td 0.5) at z 0 above a BSDF proxy (the TT4 constant,
    // T 0.8) at z -0.01 with thickness 0.05, and a black absorber at z -0.03,
    // inside the proxy's thickness: the photons the diffuser scattered meet the
    // proxy's front, which transmits 0.8 of them from z -0.06, past the absorber:
    // T = 0.4 for every incidence. Without the diffuser the photons reach the
    // proxy unscattered, pass it and are absorbed: T = 0.
    TempDir dir;
    const std::string file = data("bsdf/ignis_simple_tensor_trans_tt4.xml");
    const std::string proxy = "void BSDF p\n6 0.05 " + file + " 0 1 0 .\n0\n0\n" + square("p", "proxy", -0.01) +
                              "void plastic black\n0\n0\n5 0 0 0 0 0\n" + square("black", "absorber", -0.03);
    const std::string diffuser = "void trans d\n0\n0\n7 0.5 0.5 0.5 0 0 1 0\n" + square("d", "diffuser", 0);
    write_file(dir / "with.rad", diffuser + proxy);
    write_file(dir / "without.rad", proxy);
    const std::string args = "-c 200 -dim -0.5 0.5 -0.5 0.5 -0.1 0.01 --periodic xy";
    const Run with = genbsdf(dir, args, (dir / "with.rad").string());
    std::vector<double> want(with.backward.size(), 0.4);
    const Agreement a = agreement(with.backward, want, true);
    CHECK(a.rms_z < 1.3);
    CHECK(a.beyond3 <= 3);
    CHECK(std::fabs(hemi(matrix(with.doc, BlockDirection::TransmissionBack)) - 0.4) < 0.005);
    CHECK(hemi(matrix(with.doc, BlockDirection::ReflectionBack)) < 1e-9);
    const Run without = genbsdf(dir, args, (dir / "without.rad").string());
    CHECK(hemi(matrix(without.doc, BlockDirection::TransmissionBack)) == 0);
}

TEST_CASE("genbsdf: bad BSDF materials get one line naming the file and line, and nothing is written (issue 23)") {
    TempDir dir;
    const std::string grate = data("bsdf/pyradiance_metalGrate_klems.xml");
    struct Bad {
        std::string scene, message, args = "";
    };
    write_file(dir / "broken.xml", "<?xml version=\"1.0\"?>\n<WindowElement>\n<Optical>\n</WindowElement>\n");
    write_file(dir / "vars.cal", "upx = 0; upz = Nz * 2;\n");
    const Bad cases[] = {
        {bsdf_material("m", "missing.xml") + square("m", "s", 0),
         "scene.rad:1: BSDF 'm': BSDF file 'missing.xml' not found (next to the scene or on RAYPATH)"},
        {bsdf_material("m", (dir / "broken.xml").string()) + square("m", "s", 0), "broken.xml:"},
        {"void BSDF m\n6 0 " + grate + " 0 0 1 .\n0\n0\n" + square("m", "s", 0),
         "scene.rad:5: polygon 's': the up vector (0 0 1) of BSDF material 'm' is parallel to its normal"},
        {"void BSDF m\n6 abc " + grate + " 0 1 0 .\n0\n0\n" + square("m", "s", 0),
         "scene.rad:1: BSDF 'm' thickness 'abc': abc is not a constant"},
        {"void BSDF m\n6 0 " + grate + " upx 1 upz vars.cal\n0\n0\n" + square("m", "s", 0),
         "BSDF 'm' up vector component 'upz': Nz is not a constant"},
        {"void BSDF m\n6 0 " + grate + " 0 1 0 .\n0\n2 0.1 0.1\n" + square("m", "s", 0),
         "scene.rad:1: BSDF 'm' needs 0, 3, 6 or 9 real arguments, got 2"},
        {"void aBSDF m\n3 " + grate + " 0 1\n0\n0\n" + square("m", "s", 0),
         "scene.rad:1: aBSDF 'm' needs 5 or more string arguments"},
    };
    for (const Bad& b : cases) {
        CAPTURE(b.scene);
        write_file(dir / "scene.rad", b.scene);
        const auto out = dir / "out.xml";
        const auto r = run_tool("genbsdf", "-c 10 -n 1 -o " + quote(out) + " " + quote(dir / "scene.rad"));
        CHECK(r.status != 0);
        CHECK_MESSAGE(r.err.find(b.message) != std::string::npos, r.err);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK(!std::filesystem::exists(out));
    }
    // A band the file does not have: the bands it has are named.
    write_file(dir / "scene.rad", bsdf_material("m", grate) + square("m", "s", 0));
    write_file(dir / "solar.rad", "");
    const auto out = dir / "out.xml";
    const auto r = run_tool("genbsdf", "-c 10 -n 1 --band Solar " + quote(dir / "solar.rad") + " -o " + quote(out) + " " +
                                           quote(dir / "scene.rad"));
    CHECK(r.status != 0);
    CHECK_MESSAGE(r.err.find("has no Solar data to trace (its bands: Visible)") != std::string::npos, r.err);
    CHECK(!std::filesystem::exists(out));
}
