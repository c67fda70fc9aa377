// bsdfplot: end-to-end runs of build/bin/bsdfplot whose PNGs are decoded and
// checked pixel by pixel against the library's values and the documented geometry.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <cairo.h>

#include <bsdfplot/colormap.h>
#include <bsdfplot/projection.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>

#include "bsdfplot_helpers.h"
#include "run_tool.h"

using testing::run_tool;
using namespace bsdfplot_test;

namespace {

std::string bsdf_data(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }
std::string q(const std::string& s) { return "'" + s + "'"; }
std::string q(const std::filesystem::path& p) { return q(p.string()); }

// A decoded PNG: pixel colours as sRGB in [0, 1].
struct Image {
    int width = 0, height = 0;
    std::vector<std::uint32_t> px;  // 0xAARRGGBB
    std::uint32_t at(int x, int y) const { return px[std::size_t(y) * width + x]; }
    bsdfplot::Rgb rgb(int x, int y) const {
        const std::uint32_t v = at(x, y);
        return {((v >> 16) & 255) / 255.0, ((v >> 8) & 255) / 255.0, (v & 255) / 255.0};
    }
};

Image decode_png(const std::filesystem::path& path) {
    Image img;
    cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
    const bool ok = cairo_surface_status(s) == CAIRO_STATUS_SUCCESS;
    CHECK_MESSAGE(ok, path << " does not decode as a PNG");
    if (ok) {
        cairo_surface_flush(s);
        img.width = cairo_image_surface_get_width(s);
        img.height = cairo_image_surface_get_height(s);
        const int stride = cairo_image_surface_get_stride(s);
        const unsigned char* data = cairo_image_surface_get_data(s);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                std::uint32_t v;
                std::memcpy(&v, data + std::size_t(y) * stride + 4 * x, 4);
                if (cairo_image_surface_get_format(s) == CAIRO_FORMAT_RGB24) v |= 0xff000000u;
                img.px.push_back(v);
            }
    }
    cairo_surface_destroy(s);
    return img;
}

// The geometry bsdfplot --describe prints.
struct Described {
    int width = 0, height = 0;
    std::vector<bsdfplot::DiskLayout> disks;
    std::vector<std::array<double, 4>> plots;
};

Described parse_describe(const std::string& out) {
    Described d;
    std::istringstream in(out);
    std::string word;
    while (in >> word) {
        if (word == "page") {
            in >> d.width >> d.height;
        } else if (word == "disk") {
            int k;
            std::string centre, radius;
            bsdfplot::DiskLayout l;
            in >> k >> centre >> l.cx >> l.cy >> radius >> l.radius;
            d.disks.push_back(l);
        } else if (word == "plot") {
            int k;
            std::array<double, 4> r{};
            in >> k >> r[0] >> r[1] >> r[2] >> r[3];
            d.plots.push_back(r);
        }
    }
    return d;
}

// "min X max Y min_positive Z" of each --verbose panel line.
struct Extremes {
    double min = 0, max = 0, min_positive = 0;
};
std::vector<Extremes> parse_verbose(const std::string& err) {
    std::vector<Extremes> v;
    const std::regex re(R"(: min (\S+) max (\S+) min_positive (\S+))");
    for (std::sregex_iterator it(err.begin(), err.end(), re), end; it != end; ++it)
        v.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3])});
    return v;
}

bool same_colour(std::uint32_t a, std::uint32_t b) { return (a & 0xffffff) == (b & 0xffffff); }

// Number of lines of a text (a last line without '\n' counts).
int line_count(const std::string& s) {
    return int(std::count(s.begin(), s.end(), '\n')) + (!s.empty() && s.back() != '\n' ? 1 : 0);
}

bool is_empty_dir(const std::filesystem::path& p) { return std::filesystem::is_empty(p); }

}  // namespace

// ------------------------------------------------------------------ end to end

TEST_CASE("bsdfplot: --help lists every option with its default; usage errors exit 2, one line") {
    const auto h = run_tool("bsdfplot", "--help");
    CHECK(h.status == 0);
    int options = 0;
    std::istringstream in(h.out);
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("  -", 0) == 0) {
            ++options;
            CHECK_MESSAGE(line.find("(default") != std::string::npos, line);
        }
    CHECK(options == 14);
    CHECK(h.out.find("EQUAL-AREA") != std::string::npos);
    CHECK(h.out.find("Lambert") != std::string::npos);

    testing::TempDir dir;
    const std::string file = q(bsdf_data("ignis_simple_tensor_trans_tt4.xml"));
    for (const std::string& args :
         {file, file + " -o " + q(dir / "x.jpg"), file + " -o " + q(dir / "x"), file + " -o " + q(dir / "x.png") + " --in 30",
          file + " -o " + q(dir / "x.png") + " --in 10 0 --in 20 0", file + " -o " + q(dir / "x.png") + " --in 95 0",
          file + " -o " + q(dir / "x.png") + " --block tt", file + " -o " + q(dir / "x.png") + " --band Purple",
          file + " -o " + q(dir / "x.png") + " --hemispherical --cells", file + " -o " + q(dir / "x.png") + " --size 12",
          file + " -o " + q(dir / "x.png") + " --bogus", std::string("-o ") + q(dir / "x.png")}) {
        const auto r = run_tool("bsdfplot", args);
        INFO(args << " -> " << r.err);
        CHECK(r.status == 2);
        CHECK(line_count(r.err) == 1);
        CHECK(r.err.rfind("bsdfplot: error: ", 0) == 0);
        CHECK(is_empty_dir(dir.path));
    }
    const auto e = run_tool("bsdfplot", file + " -o " + q(dir / "plot.jpeg"));
    CHECK(e.err.find("plot.jpeg") != std::string::npos);
}

TEST_CASE("bsdfplot: the constant 0.8/pi tree is one colour over the whole disk") {
    testing::TempDir dir;
    const std::string file = bsdf_data("ignis_simple_tensor_trans_tt4.xml");
    for (const char* in : {"0 0", "35 70"}) {
        const auto r = run_tool("bsdfplot", q(file) + " --plain --describe --verbose --in " + std::string(in) + " -o " + q(dir / "c.png"));
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const Described d = parse_describe(r.out);
        REQUIRE(d.disks.size() == 1);
        CHECK(d.width == 640);
        CHECK(d.disks[0].cx == 260);  // the documented layout of the default size
        CHECK(d.disks[0].cy == 300);
        CHECK(d.disks[0].radius == 200);
        const std::vector<Extremes> ex = parse_verbose(r.err);
        REQUIRE(ex.size() == 1);
        CHECK(ex[0].min == doctest::Approx(0.8 / bsdf::kPi).epsilon(1e-7));
        CHECK(ex[0].max == doctest::Approx(0.8 / bsdf::kPi).epsilon(1e-7));
        const Image img = decode_png(dir / "c.png");
        REQUIRE(img.width == d.width);
        REQUIRE(img.height == d.height);
        const bsdfplot::DiskLayout& disk = d.disks[0];
        const std::uint32_t first = img.at(int(disk.cx), int(disk.cy));
        int sampled = 0, different = 0;
        for (int y = int(disk.cy - disk.radius); y < disk.cy + disk.radius; ++y)
            for (int x = int(disk.cx - disk.radius); x < disk.cx + disk.radius; ++x) {
                const bsdf::Point2 p = bsdfplot::page_to_disk({x + 0.5, y + 0.5}, disk);
                if (p.x * p.x + p.y * p.y >= 0.97 * 0.97) continue;  // away from the horizon line
                ++sampled;
                different += !same_colour(img.at(x, y), first);
            }
        CHECK(sampled > 100000);
        CHECK(different == 0);
        // A constant takes the top colour of the map.
        CHECK(same_colour(first, packed(bsdfplot::colormap(1))));
        // Outside the disk the page is white.
        CHECK(same_colour(img.at(5, int(disk.cy)), 0xffffffffu));
    }
    // Without --plain the rings, spokes and marks are drawn over it.
    const auto r = run_tool("bsdfplot", q(file) + " -o " + q(dir / "o.png"));
    REQUIRE(r.status == 0);
    const Image img = decode_png(dir / "o.png");
    const std::uint32_t top = packed(bsdfplot::colormap(1));
    CHECK_FALSE(same_colour(img.at(260 + 100, 300), top));  // on the 0 degree spoke
    CHECK(same_colour(img.at(260 + 75, 300 - 20), top));     // between rings and spokes
}

TEST_CASE("bsdfplot: a mirror's peak lands on the pixel its direction projects to") {
    if (!std::filesystem::exists(testing::bin("genbsdf"))) {
        MESSAGE("genbsdf not built: mirror test skipped");
        return;
    }
    // A flat mirror (rs 0.9) filling the sample, as a TensorTree4 of 2^5 cells
    // per axis: a photon of incident cell (ix, iy) leaves in the exiting cell
    // with the same square coordinates (tensor-tree.md §3: the mirror is the
    // diagonal), so the incident direction at a cell's centre puts the whole
    // reflected peak in the one cell around its mirror direction.
    testing::TempDir dir;
    testing::write_file(dir / "mirror.mgf",
                        "m mir =\n\tc\n\trs 0.9 0\n\tsides 2\n"
                        "v a =\n\tp -0.5 -0.5 -0.001\nv b =\n\tp 0.5 -0.5 -0.001\n"
                        "v c =\n\tp 0.5 0.5 -0.001\nv d =\n\tp -0.5 0.5 -0.001\nf a b c d\n");
    const auto g = run_tool("genbsdf", "--quiet -t4 5 -c 64 -o " + q(dir / "mirror.xml") + " " + q(dir / "mirror.mgf"));
    REQUIRE_MESSAGE(g.status == 0, g.err);
    const int n = 32;
    for (const auto& [ix, iy] : {std::pair{23, 10}, std::pair{6, 19}, std::pair{16, 16}}) {
        const bsdf::Vec3 in = bsdf::incident_from_square({(ix + 0.5) / n, (iy + 0.5) / n}, 1);
        const double theta = std::acos(in.z) / kDeg, phi = std::atan2(in.y, in.x) / kDeg;
        char args[256];
        std::snprintf(args, sizeof args, " --block rf --plain --describe --in %.12g %.12g -o ", theta, phi);
        const auto r = run_tool("bsdfplot", q(dir / "mirror.xml") + args + q(dir / "m.png"));
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const Described d = parse_describe(r.out);
        REQUIRE(d.disks.size() == 1);
        const bsdfplot::DiskLayout& disk = d.disks[0];
        // Expected: the mirror direction o = (-in.x, -in.y, in.z) on the documented
        // projection, radius sqrt(2) sin(theta/2) at azimuth atan2(o.y, o.x), disk
        // +Y page up.
        const double rad = std::sqrt(2.0) * std::sin(theta * kDeg / 2), az = std::atan2(-in.y, -in.x);
        const double ex = disk.cx + disk.radius * rad * std::cos(az), ey = disk.cy - disk.radius * rad * std::sin(az);
        // The brightest pixels in the map's order, and their centroid.
        const Image img = decode_png(dir / "m.png");
        double best = -1;
        std::vector<std::pair<int, int>> peak;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                const bsdf::Point2 p = bsdfplot::page_to_disk({x + 0.5, y + 0.5}, disk);
                if (p.x * p.x + p.y * p.y >= 0.98) continue;
                const double t = bsdfplot::colormap_position(img.rgb(x, y));
                if (t > best + 1e-9) {
                    best = t;
                    peak.clear();
                }
                if (t > best - 1e-9) peak.emplace_back(x, y);
            }
        REQUIRE(!peak.empty());
        double sx = 0, sy = 0;
        for (const auto& [x, y] : peak) {
            sx += x + 0.5;
            sy += y + 0.5;
        }
        sx /= double(peak.size());
        sy /= double(peak.size());
        INFO("cell " << ix << "," << iy << ": theta " << theta << " phi " << phi << ", expected (" << ex << ", " << ey
                     << "), peak of " << peak.size() << " pixels at (" << sx << ", " << sy << ")");
        CHECK(best > 0.99);
        CHECK(peak.size() > 20);   // one cell, about (2 R / 32)^2 pixels
        CHECK(peak.size() < 400);
        MESSAGE("mirror peak " << std::hypot(sx - ex, sy - ey) << " px from its projected direction (theta " << theta
                               << ", phi " << phi << ")");
        CHECK(std::hypot(sx - ex, sy - ey) <= 2.0);
        // With the overlays, the mirror mark (white on black) is drawn there.
        const auto m = run_tool("bsdfplot", q(dir / "mirror.xml") + " --block rf --in " + std::to_string(theta) + " " +
                                                std::to_string(phi) + " -o " + q(dir / "marks.png"));
        REQUIRE(m.status == 0);
        const Image marks = decode_png(dir / "marks.png");
        int white = 0;
        for (int y = int(ey) - 8; y <= int(ey) + 8; ++y)
            for (int x = int(ex) - 8; x <= int(ex) + 8; ++x) {
                const bsdfplot::Rgb c = marks.rgb(x, y);
                white += std::min({c.r, c.g, c.b}) > 0.9;  // no colour of the map is near white
            }
        CHECK(white > 10);
    }
}

TEST_CASE("bsdfplot: the colour bar's end labels are the slice's minimum and maximum") {
    struct Case {
        std::string file, block;
        double theta, phi;
        bool zero_min;
    };
    const Case cases[] = {
        {"frads_blinds30_klems.xml", "tf", 30, 40, false},
        {"ignis_simple_tensor_d3_refl_tt4.xml", "rf", 20, 100, false},
        {"pyradiance_blindsT3_tt3_recoverline.xml", "tb", 50, 200, false},
        {"ignis_simple_tensor_d2_trans_tt4.xml", "tf", 30, 40, true},  // zeros and one positive value
    };
    testing::TempDir dir;
    for (const Case& c : cases) {
        INFO(c.file << " " << c.block);
        char in[64];
        std::snprintf(in, sizeof in, " --in %g %g", c.theta, c.phi);
        const std::string args = q(bsdf_data(c.file)) + " --block " + c.block + in + " --describe --verbose -o ";
        const auto r = run_tool("bsdfplot", args + q(dir / "bar.svg"));
        REQUIRE_MESSAGE(r.status == 0, r.err);
        const Described d = parse_describe(r.out);
        REQUIRE(d.disks.size() == 1);
        // The library's extremes over the tool's documented sampling: every pixel
        // centre strictly inside the disk.
        const bsdf::Bsdf b = bsdf::Bsdf::load(bsdf_data(c.file));
        const bsdf::BlockDirection block = c.block == "tf"   ? bsdf::BlockDirection::TransmissionBack
                                           : c.block == "tb" ? bsdf::BlockDirection::TransmissionFront
                                                             : bsdf::BlockDirection::ReflectionBack;
        const bsdf::Vec3 iv =
            bsdf::direction_from_angles(c.theta * kDeg, c.phi * kDeg, bsdf::incident_side(block));
        const bsdfplot::DiskLayout& disk = d.disks[0];
        double lo = INFINITY, hi = -INFINITY, lo_pos = INFINITY;
        for (int y = int(std::floor(disk.cy - disk.radius)); y < disk.cy + disk.radius; ++y)
            for (int x = int(std::floor(disk.cx - disk.radius)); x < disk.cx + disk.radius; ++x) {
                const bsdf::Point2 p = bsdfplot::page_to_disk({x + 0.5, y + 0.5}, disk);
                if (!(p.x * p.x + p.y * p.y < 1)) continue;
                const double f = b.eval(iv, bsdfplot::disk_to_direction(p, bsdf::exiting_side(block)));
                lo = std::min(lo, f);
                hi = std::max(hi, f);
                if (f > 0) lo_pos = std::min(lo_pos, f);
            }
        const std::vector<Extremes> ex = parse_verbose(r.err);
        REQUIRE(ex.size() == 1);
        CHECK(ex[0].min == lo);
        CHECK(ex[0].max == hi);
        CHECK(ex[0].min_positive == lo_pos);
        // Independently of the picture's sampling and projection: a Klems slice is
        // one matrix column, so its extremes are f at the exiting patch centres.
        if (const bsdf::DataBlock* data = b.data_block(block); data && data->is_matrix()) {
            const bsdf::KlemsBasis& basis = data->matrix().exiting;
            double cmin = INFINITY, cmax = -INFINITY;
            for (int j = 0; j < basis.size(); ++j) {
                bsdf::Vec3 o = basis.patch_center(j);
                o.z *= bsdf::exiting_side(block);
                const double f = b.eval(iv, o);
                cmin = std::min(cmin, f);
                cmax = std::max(cmax, f);
            }
            CHECK(ex[0].min == doctest::Approx(cmin).epsilon(1e-9));
            CHECK(ex[0].max == doctest::Approx(cmax).epsilon(1e-9));
        }
        CHECK((lo == 0) == c.zero_min);
        // The SVG's labels (its <desc> repeats the bar's words).
        const std::string svg = testing::read_file(dir / "bar.svg");
        std::smatch m;
        REQUIRE(std::regex_search(svg, m, std::regex(R"(<desc>colour bar: bottom (\S+) top (\S+) \(f in 1/sr, log scale; bottom = ([a-z ]+) over)")));
        const double bottom = c.zero_min ? lo_pos : lo;
        CHECK(std::stod(m[1]) == doctest::Approx(bottom).epsilon(5e-4));
        CHECK(std::stod(m[2]) == doctest::Approx(hi).epsilon(5e-4));
        CHECK(m[3] == std::string(c.zero_min ? "smallest positive f" : "minimum of f"));
        CHECK(svg.rfind("<?xml", 0) == 0);
        CHECK(svg.find("</svg>") != std::string::npos);
        // --linear labels the true minimum, even 0.
        const auto l = run_tool("bsdfplot", args + q(dir / "lin.svg") + " --linear");
        REQUIRE(l.status == 0);
        const std::string lsvg = testing::read_file(dir / "lin.svg");
        REQUIRE(std::regex_search(lsvg, m, std::regex(R"(<desc>colour bar: bottom (\S+) top (\S+) \(f in 1/sr, linear)")));
        CHECK(std::stod(m[1]) == doctest::Approx(lo).epsilon(5e-4));
    }
}

TEST_CASE("bsdfplot: --grid draws one panel per direction on one shared scale") {
    testing::TempDir dir;
    const std::string file = q(bsdf_data("ignis_simple_tensor_d3_refl_tt4.xml"));
    const auto r = run_tool("bsdfplot", file + " --block rf --grid --plain --in 0 0 --in 30 0 --in 60 90 --in 45 200 "
                                               "--in 10 10 --describe --verbose -o " + q(dir / "g.png"));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const Described d = parse_describe(r.out);
    REQUIRE(d.disks.size() == 5);
    const std::vector<Extremes> ex = parse_verbose(r.err);
    REQUIRE(ex.size() == 5);
    double lo = INFINITY, hi = -INFINITY;
    for (const Extremes& e : ex) {
        lo = std::min(lo, e.min);
        hi = std::max(hi, e.max);
    }
    std::smatch m;
    REQUIRE(std::regex_search(r.err, m, std::regex(R"(colour bar: bottom (\S+) top (\S+))")));
    CHECK(std::stod(m[1]) == doctest::Approx(lo).epsilon(5e-4));
    CHECK(std::stod(m[2]) == doctest::Approx(hi).epsilon(5e-4));
    const Image img = decode_png(dir / "g.png");
    CHECK(img.width == d.width);
    CHECK(img.height == d.height);
    // 3 columns, 2 rows; panels do not overlap; every disk is painted with map colours.
    for (std::size_t k = 0; k < d.disks.size(); ++k) {
        const bsdfplot::DiskLayout& a = d.disks[k];
        for (std::size_t j = k + 1; j < d.disks.size(); ++j)
            CHECK(std::hypot(a.cx - d.disks[j].cx, a.cy - d.disks[j].cy) > 2 * a.radius);
        const bsdfplot::Rgb c = img.rgb(int(a.cx + 0.3 * a.radius), int(a.cy + 0.2 * a.radius));
        const bsdfplot::Rgb back = bsdfplot::colormap(bsdfplot::colormap_position(c));
        CHECK(std::fabs(back.r - c.r) + std::fabs(back.g - c.g) + std::fabs(back.b - c.b) < 0.02);
    }
}

TEST_CASE("bsdfplot: --hemispherical plots T and R against theta; PDF and SVG pages") {
    testing::TempDir dir;
    const std::string file = q(bsdf_data("ignis_simple_tensor_trans_tt4.xml"));
    const auto r = run_tool("bsdfplot", file + " --hemispherical --describe -o " + q(dir / "h.png"));
    REQUIRE_MESSAGE(r.status == 0, r.err);
    const Described d = parse_describe(r.out);
    REQUIRE(d.plots.size() == 4);
    const Image img = decode_png(dir / "h.png");
    REQUIRE(img.width == d.width);
    // T = 0.8 at every angle from either side (a lone transmission serves both,
    // xml-format.md §9) on a 0..1 axis; R = 0.
    auto coloured = [&](int x, int y) {
        const bsdfplot::Rgb c = img.rgb(x, y);
        return std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 0.3;
    };
    for (int k : {0, 2}) {
        const auto& p = d.plots[k];
        for (double theta : {10.0, 40.0, 75.0}) {
            const int x = int(p[0] + p[2] * theta / 90);
            int hits_08 = 0, hits_05 = 0;
            for (int dx = -3; dx <= 3; ++dx)
                for (int dy = -3; dy <= 3; ++dy) {
                    hits_08 += coloured(x + dx, int(p[1] + p[3] * (1 - 0.8)) + dy);
                    hits_05 += coloured(x + dx, int(p[1] + p[3] * (1 - 0.5)) + dy);
                }
            CHECK(hits_08 > 0);
            CHECK(hits_05 == 0);
        }
    }
    for (const char* ext : {"pdf", "svg"}) {
        const std::string out = (dir / (std::string("h.") + ext)).string();
        const auto v = run_tool("bsdfplot", file + " --hemispherical -o " + q(out));
        REQUIRE(v.status == 0);
        const std::string bytes = testing::read_file(out);
        CHECK(bytes.rfind(ext == std::string("pdf") ? "%PDF-" : "<?xml", 0) == 0);
        CHECK(bytes.find("directional-hemispherical") != std::string::npos);  // <title> / Title metadata
    }
}

TEST_CASE("bsdfplot: bands: Visible by default, --band Solar, a Solar-only file") {
    testing::TempDir dir;
    const std::string text = testing::read_file(bsdf_data("ignis_simple_tensor_trans_tt4.xml"));
    const std::size_t a = text.find("\t<WavelengthData>"), e = text.find("</WavelengthData>\n") + 18;
    REQUIRE(a != std::string::npos);
    std::string solar = text.substr(a, e - a);
    solar.replace(solar.find(">Visible<"), 9, ">Solar<");
    solar.replace(solar.find("0.254647909"), 11, "0.1");
    std::string two = text;
    two.insert(e, solar);
    testing::write_file(dir / "two.xml", two);
    std::string only = text;
    only.replace(only.find(">Visible<"), 9, ">Solar<");
    testing::write_file(dir / "solar.xml", only);
    struct Case {
        std::string file, band;
        double f;
        std::string label;
    };
    for (const Case& c : {Case{"two.xml", "", 0.254647909, "Visible"}, Case{"two.xml", "--band Solar", 0.1, "Solar"},
                          Case{"two.xml", "--band visible", 0.254647909, "Visible"},
                          Case{"solar.xml", "", 0.254647909, "Solar"}}) {
        INFO(c.file << " " << c.band);
        const auto r = run_tool("bsdfplot", q(dir / c.file) + " " + c.band + " --verbose -o " + q(dir / "b.png"));
        REQUIRE_MESSAGE(r.status == 0, r.err);
        CHECK(r.err.find("band " + c.label + ",") != std::string::npos);
        const std::vector<Extremes> ex = parse_verbose(r.err);
        REQUIRE(ex.size() == 1);
        CHECK(ex[0].max == doctest::Approx(c.f).epsilon(1e-6));
    }
    const auto r = run_tool("bsdfplot", q(dir / "solar.xml") + " --band Visible -o " + q(dir / "none.png"));
    CHECK(r.status == 1);
    CHECK(line_count(r.err) == 1);
    CHECK(r.err.find("solar.xml") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "none.png"));
}

TEST_CASE("bsdfplot: every shared BSDF file plots; broken files are refused with one line") {
    testing::TempDir dir;
    // Every XML anywhere in ../shared/data: xml/ in all three views, the others
    // (Radiance genBSDF's outputs in reference/, ...) in the main view.
    const std::filesystem::path shared = std::filesystem::path(FASTBSDF_SHARED_DATA);
    if (!std::filesystem::is_directory(shared / "xml")) {
        MESSAGE("no " << shared << ": the shared files are skipped");
    } else {
        int files = 0;
        for (const auto& entry : std::filesystem::recursive_directory_iterator(shared)) {
            if (entry.path().extension() != ".xml") continue;
            ++files;
            const bool all_views = entry.path().parent_path().filename() == "xml";
            for (const char* opt : {"", "--hemispherical", "--cells --in 40 75"}) {
                if (!all_views && *opt) continue;
                const auto out = dir / "p.png";
                const auto r = run_tool("bsdfplot", q(entry.path()) + " " + std::string(opt) + " --describe -o " + q(out));
                INFO(entry.path().filename() << " " << opt << ": " << r.err);
                CHECK(r.status == 0);
                CHECK(r.err.empty());
                const Described d = parse_describe(r.out);
                const Image img = decode_png(out);
                CHECK(img.width == d.width);
                CHECK(img.height == d.height);
                std::filesystem::remove(out);
            }
        }
        CHECK(files >= 20);
    }
    // Broken input: a truncated file, a missing one, XML that is not a BSDF.
    const std::string text = testing::read_file(bsdf_data("ignis_simple_tensor_trans_tt4.xml"));
    testing::write_file(dir / "truncated.xml", text.substr(0, text.size() / 2));
    testing::write_file(dir / "other.xml", "<?xml version=\"1.0\"?>\n<Nothing/>\n");
    const std::filesystem::path out_dir = dir / "out";
    std::filesystem::create_directory(out_dir);
    for (const std::string name : {"truncated.xml", "other.xml", "missing.xml"})
        for (const std::string ext : {"png", "svg", "pdf"}) {
            const auto r = run_tool("bsdfplot", q(dir / name) + " -o " + q(out_dir / ("x." + ext)));
            INFO(name << " -> " << r.err);
            CHECK(r.status == 1);
            CHECK(line_count(r.err) == 1);
            CHECK(r.err.rfind("bsdfplot: error: ", 0) == 0);
            CHECK(r.err.find(name) != std::string::npos);
            CHECK(is_empty_dir(out_dir));  // no output, no temporary file
        }
    // An output that cannot be written: one line naming it, nothing left.
    const auto w = run_tool("bsdfplot", q(bsdf_data("ignis_simple_tensor_trans_tt4.xml")) + " -o " +
                                            q(dir / "no" / "such" / "dir.png"));
    CHECK(w.status == 1);
    CHECK(line_count(w.err) == 1);
    CHECK(w.err.find("dir.png") != std::string::npos);
}

TEST_CASE("bsdfplot: --cells outlines the Klems patches where the basis puts them") {
    // Klems full, band 1 spans 5-15 degrees in 8 patches centred on 0, 45, ...
    // degrees: at azimuth 45 the 5 degree ring is a patch edge, 10 degrees is
    // inside a patch.
    testing::TempDir dir;
    const std::string file = q(bsdf_data("frads_blinds30_klems.xml"));
    const auto a = run_tool("bsdfplot", file + " --describe -o " + q(dir / "a.png"));
    const auto b = run_tool("bsdfplot", file + " --cells -o " + q(dir / "b.png"));
    REQUIRE(a.status == 0);
    REQUIRE(b.status == 0);
    const bsdfplot::DiskLayout disk = parse_describe(a.out).disks.at(0);
    const Image plain = decode_png(dir / "a.png"), cells = decode_png(dir / "b.png");
    auto pixel = [&](double theta, double phi) {
        const double r = bsdfplot::theta_to_radius(theta * kDeg);
        const bsdfplot::PagePoint p = bsdfplot::disk_to_page({r * std::cos(phi * kDeg), r * std::sin(phi * kDeg)}, disk);
        return std::pair{int(p.x), int(p.y)};
    };
    for (double phi : {45.0, 135.0, 225.0, 315.0}) {
        const auto [ex, ey] = pixel(5, phi);
        const auto [ix, iy] = pixel(10, phi);
        CHECK_FALSE(same_colour(plain.at(ex, ey), cells.at(ex, ey)));
        CHECK(same_colour(plain.at(ix, iy), cells.at(ix, iy)));
    }
}
