#include <libgen/io/radiance_genblinds.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <libreduce/core/error.h>

namespace bsdf {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kFacetDeg = 3;  // the largest arc a curved slat's facet spans

struct P3 {
    double x, y, z;
};

double number(const std::string& w, const char* what) {
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0' || !std::isfinite(v))
        throw UsageError(std::string("genblinds: bad ") + what + " '" + w + "'");
    return v;
}

}  // namespace

std::string radiance_genblinds(const std::vector<std::string>& a) {
    static const char* usage = "genblinds: Usage: genblinds mat name depth width height nslats angle [-r|+r rcurv]";
    if (a.size() != 7 && a.size() != 9) throw UsageError(usage);
    const std::string& mat = a[0];
    const std::string& name = a[1];
    const double depth = number(a[2], "depth"), width = number(a[3], "width"), height = number(a[4], "height");
    const double nd = number(a[5], "slat count"), angle = number(a[6], "angle");
    if (nd != std::floor(nd) || nd < 1) throw UsageError("genblinds: the slat count must be a whole number >= 1");
    const int n_slats = int(nd);
    double rcurv = 0;
    if (a.size() == 9) {
        if (a[7] == "-r") rcurv = number(a[8], "curvature radius");
        else if (a[7] == "+r") rcurv = -number(a[8], "curvature radius");
        else throw UsageError(usage);
    }
    if (!(depth > 0) || !(width > 0)) throw UsageError("genblinds: depth and width must be above 0");
    // Each facet as its four corners, before the slat's height offset.
    std::vector<std::array<P3, 4>> facets;
    auto flat = [&](double d, double tilt, P3 at) {
        const double dx = d * std::cos(tilt), dz = d * std::sin(tilt);
        facets.push_back({P3{at.x, 0, at.z}, P3{at.x, width, at.z}, P3{at.x + dx, width, at.z + dz},
                          P3{at.x + dx, 0, at.z + dz}});
    };
    const double deg = kPi / 180;
    if (rcurv == 0) {
        flat(depth, angle * deg, {0, 0, 0});
    } else {
        const double r = std::fabs(rcurv);
        if (depth > 2 * r) throw UsageError("genblinds: the curvature radius must be at least half the depth");
        // The arc through both edges spans theta; it is cut into equal facets of
        // at most kFacetDeg, their chords `chord` long, starting from the arc's
        // first edge, which sits at the origin.
        const double theta = 2 * std::asin(depth / (2 * r));
        const int n = int(theta / (kFacetDeg * deg) + 0.99999);
        const double step = theta / n;  // radians per facet
        const double chord = 2 * r * std::sin(step / 2);
        const double beta = (kPi - theta) / 2, gamma = beta - angle * deg;
        // The arc's points at parameter k (0 .. n), relative to its first point.
        P3 first{};
        auto arc = [&](int k) {
            return rcurv < 0 ? P3{-r * std::cos(gamma + k * step), 0, r * std::sin(gamma + k * step)}
                             : P3{r * std::cos(gamma + theta - k * step), 0, -r * std::sin(gamma + theta - k * step)};
        };
        first = rcurv < 0 ? P3{-r * std::cos(gamma), 0, r * std::sin(gamma)}
                          : P3{r * std::cos(gamma + theta), 0, -r * std::sin(gamma + theta)};
        for (int k = 0; k < n; ++k) {
            const double tilt = rcurv < 0 ? (kPi - step) / 2 - (gamma + k * step)
                                          : (kPi - (gamma + theta) + k * step) - (kPi - step) / 2;
            const P3 p = arc(k);
            flat(chord, tilt, {p.x - first.x, 0, p.z - first.z});
        }
    }
    std::string out = "# genblinds";
    for (const std::string& w : a) out += " " + w;
    out += "\n";
    char buf[256];
    for (int s = 1; s <= n_slats; ++s) {
        const double z0 = height * (s - 0.5) / n_slats;
        for (std::size_t k = 0; k < facets.size(); ++k) {
            std::snprintf(buf, sizeof buf, "\n%s polygon %s.%d.%zu\n0\n0\n12\n", mat.c_str(), name.c_str(), s, k);
            out += buf;
            for (const P3& p : facets[k]) {
                std::snprintf(buf, sizeof buf, "\t%18.12g\t%18.12g\t%18.12g\n", p.x, p.y, p.z + z0);
                out += buf;
            }
        }
    }
    return out;
}

}  // namespace bsdf
