// bsdfquery FILE: evaluates a BSDF for directions read from standard input
// (bsdf.h). See --help for the conventions.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <libreduce/bsdf/bsdf.h>

namespace {

struct QueryConfig {
    std::string file;
    bool vectors = false;
    bool radiance = false;
    std::string spectrum = "Visible";
};

const char* kHelp =
    "bsdfquery: evaluate a BSDF XML file for directions read from standard input.\n"
    "\n"
    "Conventions (as Radiance's BSDF library):\n"
    "  * Local frame: +X right and +Y up when looking at the FRONT; +Z is the front normal.\n"
    "    Radiance's front (+Z) is the room (interior) side, which WINDOW 6 calls 'back':\n"
    "    XML \"Transmission Back\" is light arriving on +Z, \"Transmission Front\" light\n"
    "    arriving on -Z, \"Reflection Back\" the +Z-side reflection.\n"
    "  * Both vectors point AWAY from the surface: the incident vector points back toward the\n"
    "    light, the exiting vector toward where the light goes. Straight-through light has\n"
    "    out = -in; a mirror reflection out = (-in.x, -in.y, in.z).\n"
    "  * Angles are degrees: vector = (sin t cos p, sin t sin p, cos t); theta < 90 is the\n"
    "    front (+Z) side, theta > 90 the back (-Z) side.\n"
    "\n"
    "Input, one query per line (blank lines and lines starting with # are skipped):\n"
    "  theta_in phi_in theta_out phi_out    -> f  dh  R  T\n"
    "  theta_in phi_in                      -> dh  R  T\n"
    "  with --vectors: ix iy iz ox oy oz    -> f  dh  R  T ;  ix iy iz -> dh  R  T\n"
    "  f:  BSDF value in 1/sr, Lambertian parts included: the value stored in the file\n"
    "      (no interpolation). With --radiance, the value Radiance's libBSDF returns\n"
    "      (SDevalBSDF, as radbsdf and pyradiance print it), to 8 digits: it scales the\n"
    "      part of each stored value above the Lambertian minimum by a fixed\n"
    "      position-specific factor within 0.03 %;\n"
    "  dh: directional-hemispherical value for the incident direction (reflection +\n"
    "      transmission), R and T its reflected and transmitted parts.\n";

}  // namespace

int main(int argc, char** argv) {
    QueryConfig config;
    CLI::App app{kHelp};
    app.add_option("file", config.file, "BSDF XML file")->required();
    app.add_flag("--vectors,-v", config.vectors, "read direction vectors instead of angles");
    app.add_flag("--radiance,-r", config.radiance, "report f as Radiance's libBSDF does (see above)");
    app.add_option("--band,--spectrum,-s", config.spectrum, "band of the blocks to use: Visible, Solar, NIR, ... (default Visible)");
    CLI11_PARSE(app, argc, argv);
    try {
        const bsdf::Spectrum spectrum = bsdf::parse_spectrum(config.spectrum);
        if (spectrum == bsdf::Spectrum::Other) throw bsdf::UsageError("unknown spectrum '" + config.spectrum + "'");
        const bsdf::Bsdf b = bsdf::Bsdf::load(config.file, spectrum);
        std::string line;
        long lineno = 0;
        const unsigned kR = bsdf::kSampleAll & ~bsdf::kSampleT, kT = bsdf::kSampleAll & ~bsdf::kSampleR;
        while (std::getline(std::cin, line)) {
            ++lineno;
            const std::size_t first = line.find_first_not_of(" \t\r");
            if (first == std::string::npos || line[first] == '#') continue;
            std::istringstream in(line);
            std::vector<double> v;
            std::string tok;
            while (in >> tok) {
                char* end = nullptr;
                const double x = std::strtod(tok.c_str(), &end);
                if (end == tok.c_str() || *end != '\0' || !std::isfinite(x))
                    throw bsdf::InputError(bsdf::FileLoc{"<stdin>", lineno}, "not a number: '" + tok + "'");
                v.push_back(x);
            }
            const std::size_t per = config.vectors ? 3 : 2;
            if (v.size() != per && v.size() != 2 * per)
                throw bsdf::InputError(bsdf::FileLoc{"<stdin>", lineno},
                                       "expected " + std::to_string(per) + " or " + std::to_string(2 * per) +
                                           " numbers, found " + std::to_string(v.size()));
            auto dir = [&](std::size_t k) {
                if (config.vectors) {
                    const bsdf::Vec3 d{v[k], v[k + 1], v[k + 2]};
                    if (bsdf::length(d) <= 0)
                        throw bsdf::InputError(bsdf::FileLoc{"<stdin>", lineno}, "zero direction vector");
                    return bsdf::normalize(d);
                }
                return bsdf::direction_from_angles(v[k] * bsdf::kPi / 180, v[k + 1] * bsdf::kPi / 180);
            };
            const bsdf::Vec3 i = dir(0);
            const double r = b.direct_hemi(i, kR), t = b.direct_hemi(i, kT);
            if (v.size() == 2 * per) {
                const bsdf::Vec3 o = dir(per);
                if (config.radiance)
                    std::printf("%.8g\t%.7g\t%.7g\t%.7g\n", b.eval_radiance(i, o), r + t, r, t);
                else
                    std::printf("%.7g\t%.7g\t%.7g\t%.7g\n", b.eval(i, o), r + t, r, t);
            } else {
                std::printf("%.7g\t%.7g\t%.7g\n", r + t, r, t);
            }
        }
    } catch (const std::exception& e) {
        std::fflush(stdout);
        std::fprintf(stderr, "bsdfquery: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
