// genbsdf --band end to end: Solar and Visible in WINDOW's layout, mismatched bands, IR's TIR and emissivities.
#include <doctest/doctest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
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

// The distinct element paths of an XML text in order of first appearance (a tag
// scanner: comments and the declaration skipped; enough for BSDF files).
std::vector<std::string> element_paths(const std::string& xml) {
    std::vector<std::string> stack, out;
    std::size_t i = 0;
    while ((i = xml.find('<', i)) != std::string::npos) {
        if (xml.compare(i, 4, "<!--") == 0) { i = xml.find("-->", i); continue; }
        if (xml.compare(i, 2, "<?") == 0 || xml.compare(i, 2, "<!") == 0) { i = xml.find('>', i); continue; }
        const std::size_t end = xml.find('>', i);
        if (end == std::string::npos) break;
        const bool close = xml[i + 1] == '/', self = xml[end - 1] == '/';
        std::size_t n0 = i + (close ? 2 : 1), n1 = n0;
        while (n1 < end && !std::isspace((unsigned char)xml[n1]) && xml[n1] != '/' && xml[n1] != '>') ++n1;
        const std::string name = xml.substr(n0, n1 - n0);
        if (close) {
            if (!stack.empty()) stack.pop_back();
        } else {
            stack.push_back(name);
            std::string p;
            for (const std::string& s : stack) p += (p.empty() ? "" : "/") + s;
            if (std::find(out.begin(), out.end(), p) == out.end()) out.push_back(p);
            if (self) stack.pop_back();
        }
        i = end;
    }
    return out;
}

// "band / direction" of every block, in file order.
std::vector<std::string> block_order(const std::string& xml) {
    std::vector<std::string> out;
    for (std::size_t i = 0; (i = xml.find("<WavelengthData>", i)) != std::string::npos; ++i) {
        const std::size_t w = xml.find('>', xml.find("<Wavelength", i + 16)) + 1;
        const std::size_t d = xml.find("<WavelengthDataDirection>", i) + 25;
        out.push_back(xml.substr(w, xml.find('<', w) - w) + " / " + xml.substr(d, xml.find('<', d) - d));
    }
    return out;
}

// The ScatteringData texts of the blocks of one band, in file order.
std::vector<std::string> band_data(const std::string& xml, const std::string& band) {
    std::vector<std::string> out;
    for (std::size_t i = 0; (i = xml.find("<WavelengthData>", i)) != std::string::npos; ++i) {
        const std::size_t w = xml.find('>', xml.find("<Wavelength", i + 16)) + 1;
        if (xml.substr(w, xml.find('<', w) - w) != band) continue;
        const std::size_t s = xml.find("<ScatteringData>", i), e = xml.find("</ScatteringData>", s);
        out.push_back(xml.substr(s, e - s));
    }
    return out;
}

// The blind with its slat reflectance changed (a band's materials).
std::string blind_with_rd(const testing::TempDir& dir, const std::string& name, const std::string& rd) {
    std::string text = testing::read_file(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf");
    const std::size_t at = text.find("rd 0.7");
    REQUIRE(at != std::string::npos);
    text.replace(at, 6, "rd " + rd);
    const std::string path = (dir / name).string();
    testing::write_file(path, text);
    return path;
}

// The thermal-IR figures genbsdf --band IR prints, with their standard errors.
struct IrFigures {
    double tir = 0, s_tir = 0, front = 0, s_front = 0, back = 0, s_back = 0;
};
IrFigures ir_figures(const std::string& err) {
    IrFigures f;
    auto value = [&](const std::string& key, double& v, double& sigma) {
        const std::size_t at = err.find(key + " ");
        REQUIRE_MESSAGE(at != std::string::npos, err);
        REQUIRE(std::sscanf(err.c_str() + at + key.size(), " %lf +- %lf", &v, &sigma) == 2);
    };
    value("TIR", f.tir, f.s_tir);
    value("EmissivityFront", f.front, f.s_front);
    value("EmissivityBack", f.back, f.s_back);
    return f;
}

}  // namespace

TEST_CASE("genbsdf: --band Solar --band Visible gives the two single-band runs' blocks in WINDOW's layout") {
    testing::TempDir dir;
    const std::string solar = blind_with_rd(dir, "solar.mgf", "0.5"), visible = blind_with_rd(dir, "visible.mgf", "0.7");
    for (const std::string mode : {"+f +b -c 300", "-t4 3 +f +b -c 200"}) {
        CAPTURE(mode);
        const std::string two = (dir / "two.xml").string(), s = (dir / "s.xml").string(), v = (dir / "v.xml").string();
        const auto r2 = run_tool("genbsdf", "--quiet " + mode + " -o '" + two + "' --band Solar '" + solar +
                                                "' --band Visible '" + visible + "'");
        REQUIRE_MESSAGE(r2.status == 0, r2.err);
        REQUIRE(run_tool("genbsdf", "--quiet " + mode + " -o '" + s + "' --band Solar '" + solar + "'").status == 0);
        REQUIRE(run_tool("genbsdf", "--quiet " + mode + " -o '" + v + "' --band Visible '" + visible + "'").status == 0);
        const std::string x2 = testing::read_file(two), xs = testing::read_file(s), xv = testing::read_file(v);
        const std::vector<std::string> solar_blocks = band_data(x2, "Solar"), visible_blocks = band_data(x2, "Visible");
        CHECK(solar_blocks.size() == (mode[0] == '+' ? 4u : 3u));  // TT4 leaves out one transmission (§10.1)
        CHECK(solar_blocks == band_data(xs, "Solar"));
        CHECK(visible_blocks == band_data(xv, "Visible"));
        CHECK(solar_blocks != visible_blocks);
        CHECK(std::count(x2.begin(), x2.end(), '\n') > 0);
        CHECK(x2.find("<MGFblock") == x2.rfind("<MGFblock"));  // the geometry once

        // Both bands read back; the brighter slats reflect more.
        const BsdfDocument doc = read_bsdf_document(two);
        const Bsdf fs(doc, Spectrum::Solar), fv(doc, Spectrum::Visible);
        const Vec3 in{0, 0.5, 0.8660254};
        CHECK(fv.direct_hemi(in, kSampleR | kSampleS | kSampleD) > fs.direct_hemi(in, kSampleR | kSampleS | kSampleD) + 0.02);
    }
    // Klems: WINDOW's block order and element layout, as WinCalc's genBSDF file has them.
    const std::string two = (dir / "two.xml").string();
    REQUIRE(run_tool("genbsdf", "--quiet +f +b -c 200 -o '" + two + "' --band Visible '" + visible + "' --band Solar '" +
                                    solar + "'").status == 0);
    const std::string ours = testing::read_file(two);
    std::vector<std::string> paths, blocks;
    std::istringstream layout(testing::read_file(std::string(FASTBSDF_TEST_DATA) + "/bsdf/wincalc_SquareSlat_layout.txt"));
    for (std::string line; std::getline(layout, line);) {
        if (line.rfind("path ", 0) == 0) paths.push_back(line.substr(5));
        if (line.rfind("block ", 0) == 0) blocks.push_back(line.substr(6));
    }
    const std::string wincalc = std::string(FASTBSDF_SHARED_DATA) + "/xml/wincalc_SquareSlat_genBSDF_klems.xml";
    if (std::filesystem::exists(wincalc)) {  // the committed layout is the real file's
        const std::string w = testing::read_file(wincalc);
        CHECK(element_paths(w) == paths);
        CHECK(block_order(w) == blocks);
    }
    CHECK(block_order(ours) == blocks);  // Solar first whatever the command's order
    const std::vector<std::string> mine = element_paths(ours);
    for (const std::string& p : paths) {
        // WinCalc describes louvres in Geometry (Width, Height, Angle, Spacing);
        // genBSDF embeds MGF there.
        if (p.rfind("WindowElement/Optical/Layer/Geometry/", 0) == 0) continue;
        // The thermal-IR fields come with --band IR (below).
        if (p.find("Thermal") != std::string::npos || p.find("Emissivity") != std::string::npos || p.find("TIR") != std::string::npos)
            continue;
        CHECK_MESSAGE(std::find(mine.begin(), mine.end(), p) != mine.end(), p);
    }
    const std::vector<std::string> extras = {
        "WindowElement/FileType", "WindowElement/Optical/Layer/Material/Width",
        "WindowElement/Optical/Layer/Material/Height", "WindowElement/Optical/Layer/Geometry/MGFblock",
        "WindowElement/Optical/Layer/WavelengthData/SourceSpectrum",
        "WindowElement/Optical/Layer/WavelengthData/DetectorSpectrum",  // wrapBSDF's, as genBSDF writes them
        // Measured (issue 25), as WINDOW's files of shades carry it (WinCalc's products).
        "WindowElement/Optical/Layer/Material/PermeabilityFactor"};
    for (const std::string& p : mine)
        CHECK_MESSAGE((std::find(paths.begin(), paths.end(), p) != paths.end() ||
                       std::find(extras.begin(), extras.end(), p) != extras.end()), p);
}

TEST_CASE("genbsdf: bands whose geometry differs are refused before any tracing, naming the first difference") {
    testing::TempDir dir;
    const std::string solar = blind_with_rd(dir, "solar.mgf", "0.5");
    std::string text = testing::read_file(std::string(FASTBSDF_MODELS) + "/venetian_blind.mgf");
    // Move one vertex of the third slat by 0.1 mm.
    std::size_t at = 0;
    for (int k = 0; k < 3; ++k) at = text.find("\tp ", at + 1);
    const std::size_t eol = text.find('\n', at);
    std::istringstream in(text.substr(at + 3, eol - at - 3));
    double x, y, z;
    in >> x >> y >> z;
    char moved[96];
    std::snprintf(moved, sizeof moved, "\tp %.9g %.9g %.9g", x + 1e-4, y, z);
    text.replace(at, eol - at, moved);
    const std::string visible = (dir / "visible.mgf").string();
    testing::write_file(visible, text);
    const std::string out = (dir / "out.xml").string(), ck = (dir / "ck").string();
    const auto r = run_tool("genbsdf", "-c 2000 --checkpoint '" + ck + "' -o '" + out + "' --band Solar '" + solar +
                                           "' --band Visible '" + visible + "'");
    CHECK(r.status == 1);
    CHECK_MESSAGE(r.err.find("genbsdf: error: band Visible (" + visible + "): its geometry is not band Solar's (" + solar +
                             "): face ") == 0,
                  r.err);
    CHECK(r.err.find(" vertex ") != std::string::npos);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(std::filesystem::exists(out));
    CHECK_FALSE(std::filesystem::exists(ck));  // made just before tracing starts: nothing was traced
    // A Solar band of coloured materials is weighted by CIE Y, with a warning.
    std::string coloured = testing::read_file(solar);
    coloured.replace(coloured.find("rd 0.5"), 6, "cxy 0.45 0.3\n\trd 0.5");
    testing::write_file(solar, coloured);
    const auto c = run_tool("genbsdf", "--quiet -c 50 -o '" + out + "' --band Solar '" + solar + "'");
    CHECK(c.status == 0);
    CHECK(c.err.find("warning: band Solar (" + solar + ") has coloured materials") != std::string::npos);
    // A band without a band to hold blocks, and an unknown band, are usage errors.
    CHECK(run_tool("genbsdf", "--band IR '" + solar + "'").status == 2);
    CHECK(run_tool("genbsdf", "--band UV '" + solar + "'").err.find("--band takes Visible, Solar, NIR or IR, not 'UV'") !=
          std::string::npos);
}

TEST_CASE("genbsdf: --band IR writes TIR and the emissivities 1 - T - R (an opaque sheet, a perforated black screen)") {
    testing::TempDir dir;
    const std::string vis = (dir / "vis.mgf").string();
    testing::write_file(vis, plate_mgf());
    SUBCASE("an opaque Lambertian sheet of emissivity 0.84: EmissivityFront = 0.84, TIR = 0") {
        std::string ir = plate_mgf();
        ir.replace(ir.find("rd 0.5"), 6, "rd 0.16");
        const std::string irf = (dir / "ir.mgf").string();
        testing::write_file(irf, ir);
        const std::string out = (dir / "out.xml").string();
        // --periodic xy: the sample stands for an infinite sheet (without it, photons
        // near grazing slip past the aperture's edges: TIR 2e-5 here).
        const auto r = run_tool("genbsdf", "-c 400 --periodic xy --conductivity 0.16 -o '" + out + "' --band Visible '" + vis +
                                               "' --band IR '" + irf + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const IrFigures f = ir_figures(r.err);
        const double tir = f.tir, ef = f.front, s_f = f.s_front, eb = f.back, s_b = f.s_back;
        INFO(r.err);
        CHECK(tir == 0);
        CHECK(f.s_tir == 0);
        CHECK(s_f > 0);
        CHECK(std::fabs(ef - 0.84) < 3 * s_f);
        CHECK(std::fabs(eb - 0.84) < 3 * s_b);
        const std::string x = testing::read_file(out);
        CHECK(x.find("<TIR>0.000000</TIR>") != std::string::npos);
        CHECK(x.find("<ThermalConductivity>0.16</ThermalConductivity>") != std::string::npos);
        char want[64];
        std::snprintf(want, sizeof want, "<EmissivityFront>%.6f</EmissivityFront>", ef);
        CHECK(x.find(want) != std::string::npos);
        CHECK(x.find("<Wavelength unit=\"Integral\">Visible</Wavelength>") != std::string::npos);
        CHECK(x.find(">IR<") == std::string::npos);  // no IR blocks
    }
    SUBCASE("a thin black screen with one hole, open fraction 0.25: TIR = 0.25, emissivity 0.75") {
        // The frame around a 0.5 x 0.5 hole in a 1 x 1 sheet, black (no reflection).
        auto screen = [](const std::string& material) {
            std::string t = material;
            const double z = -0.001;
            const double xs[4] = {-0.5, -0.25, 0.25, 0.5};
            int n = 0;
            auto quad = [&](double x0, double y0, double x1, double y1) {
                const std::string k = std::to_string(n++);
                char buf[512];
                std::snprintf(buf, sizeof buf,
                              "v a%s =\n\tp %g %g %g\nv b%s =\n\tp %g %g %g\nv c%s =\n\tp %g %g %g\nv d%s =\n\tp %g %g %g\n"
                              "f a%s b%s c%s d%s\n",
                              k.c_str(), x0, y0, z, k.c_str(), x1, y0, z, k.c_str(), x1, y1, z, k.c_str(), x0, y1, z,
                              k.c_str(), k.c_str(), k.c_str(), k.c_str());
                t += buf;
            };
            quad(xs[0], xs[0], xs[3], xs[1]);  // bottom
            quad(xs[0], xs[2], xs[3], xs[3]);  // top
            quad(xs[0], xs[1], xs[1], xs[2]);  // left
            quad(xs[2], xs[1], xs[3], xs[2]);  // right
            return t;
        };
        const std::string visf = (dir / "screen_vis.mgf").string(), irf = (dir / "screen_ir.mgf").string();
        testing::write_file(visf, screen("m grey =\n\tc\n\trd 0.5\n\tsides 2\n"));
        testing::write_file(irf, screen("m grey =\n\tc\n\tsides 2\n"));  // black: emissivity 1
        const std::string out = (dir / "out.xml").string();
        const auto r = run_tool("genbsdf", "-c 1000 --periodic xy -o '" + out + "' --band Visible '" + visf +
                                               "' --band IR '" + irf + "'");
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const IrFigures f = ir_figures(r.err);
        const double tir = f.tir, s_t = f.s_tir, ef = f.front, s_f = f.s_front, eb = f.back, s_b = f.s_back;
        INFO(r.err);
        CHECK(s_t > 0);
        CHECK(std::fabs(tir - 0.25) < 3 * s_t);
        CHECK(std::fabs(ef - 0.75) < 3 * s_f);
        CHECK(std::fabs(eb - 0.75) < 3 * s_b);
    }
}
