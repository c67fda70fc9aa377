#include "options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "canvas.h"

namespace bsdfplot {

const char* const kHelp =
    "Usage: bsdfplot FILE.xml -o OUT.png|OUT.svg|OUT.pdf [options]\n"
    "Draws a BSDF XML file (Klems, TensorTree3/4, any band) with Cairo; the format follows OUT's extension.\n"
    "Main view: f(in, out) in 1/sr over the exiting hemisphere of one block for one incident direction,\n"
    "on Lambert's azimuthal EQUAL-AREA projection (radius sqrt(2) sin(theta/2), horizon at 1), seen from +Z:\n"
    "+X right, +Y up, phi counter-clockwise from +X, theta from the normal of the side drawn. Vectors point\n"
    "away from the surface (as in bsdfquery). Blocks by Radiance's names: tf = XML \"Transmission Back\"\n"
    "(light arriving on +Z), tb = \"Transmission Front\" (on -Z), rf = \"Reflection Back\" (+Z side),\n"
    "rb = \"Reflection Front\" (-Z side). Marks: o mirror, + straight through, triangle retro direction.\n"
    "\n"
    "Options (one per line, with its default):\n"
    "  -o, --output FILE    output file .png, .svg or .pdf (default: none, required unless --describe)\n"
    "  --format png|svg|pdf the format, for an OUT without its extension (/dev/stdout, a pipe) (default: OUT's extension)\n"
    "  --block tf|tb|rf|rb  block drawn (default: the first of tf, tb, rf, rb that the file has for the band)\n"
    "  --in THETA PHI       incident direction toward the light, degrees, on the block's incident side (default 0 0)\n"
    "  --grid               one panel per --in (repeat --in), sharing one colour scale (default: off)\n"
    "  --band NAME          spectrum: Visible, Solar, NIR, CIE-X, ... (default: Visible if present, else the first)\n"
    "  --linear             linear colour scale (default: log; zeros take the bottom colour)\n"
    "  --cells              outline the Klems patches or the tree's leaf cells of the slice (default: off)\n"
    "  --plain              only values inside the disk: no rings, spokes, labels, marks or cells (default: off)\n"
    "  --hemispherical      directional-hemispherical T and R against incident theta instead (default: off)\n"
    "  --size W             page width in pixels, points for SVG and PDF, 200 to 8000 (default: 640)\n"
    "  --describe           print the page size and each disk's centre and radius in pixels (default: off)\n"
    "  --verbose            print block, band, direction and the min and max of f on stderr (default: off)\n"
    "  -h, --help           print this help and exit (default: off)\n";

namespace {

double number(const std::string& opt, const char* s) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !std::isfinite(v))
        throw Usage{opt + ": not a number: '" + s + "'"};
    return v;
}

}  // namespace

Options parse_options(int argc, char** argv) {
    Options o;
    bool seen_in = false;
    std::vector<std::string> positional;
    std::optional<std::string> format;
    auto value = [&](int& k, const std::string& opt) -> const char* {
        if (k + 1 >= argc) throw Usage{opt + " needs a value"};
        return argv[++k];
    };
    for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        if (a == "-h" || a == "--help") throw Usage{};
        else if (a == "-o" || a == "--output") o.output = value(k, a);
        else if (a == "--format") format = value(k, a);
        else if (a == "--block") o.block = value(k, a);
        else if (a == "--band") o.band = value(k, a);
        else if (a == "--in") {
            if (k + 2 >= argc) throw Usage{"--in needs two numbers, THETA PHI"};
            Angles an{number(a, argv[k + 1]), number(a, argv[k + 2])};
            k += 2;
            if (!(an.theta >= 0 && an.theta < 90)) throw Usage{"--in: theta must be in [0, 90) degrees"};
            o.incident.push_back(an);
            seen_in = true;
        } else if (a == "--size") {
            const double w = number(a, value(k, a));
            if (w != std::floor(w) || w < 200 || w > 8000) throw Usage{"--size: a whole number from 200 to 8000"};
            o.size = int(w);
        } else if (a == "--grid") o.grid = true;
        else if (a == "--hemispherical") o.hemispherical = true;
        else if (a == "--cells") o.cells = true;
        else if (a == "--linear") o.linear = true;
        else if (a == "--plain") o.plain = true;
        else if (a == "--describe") o.describe = true;
        else if (a == "--verbose") o.verbose = true;
        else if (a.size() > 1 && a[0] == '-') throw Usage{"unknown option '" + a + "' (see --help)"};
        else positional.push_back(a);
    }
    if (positional.empty()) throw Usage{"no input file (bsdfplot FILE.xml -o OUT.png; see --help)"};
    if (positional.size() > 1) throw Usage{"one input file only, not '" + positional[1] + "'"};
    o.input = positional[0];
    if (o.output.empty() && !o.describe) throw Usage{"no output file: give -o OUT.png, OUT.svg or OUT.pdf"};
    if (format) {
        const auto f = format_of("x." + *format);
        if (!f) throw Usage{"--format: '" + *format + "' is not png, svg or pdf"};
        o.format = *f;
    } else if (!o.output.empty()) {
        const auto f = format_of(o.output);
        if (!f)
            throw Usage{o.output + ": unknown output format (the extension must be .png, .svg or .pdf, or give --format)"};
        o.format = *f;
    }
    if (o.block && !parse_block(*o.block)) throw Usage{"--block: '" + *o.block + "' is not tf, tb, rf or rb"};
    if (o.incident.size() > 1 && !o.grid) throw Usage{"several --in directions need --grid"};
    if (o.hemispherical && (seen_in || o.grid || o.cells || o.block || o.linear || o.plain))
        throw Usage{"--hemispherical draws every side and azimuth: no --in, --grid, --block, --cells, --linear "
                    "or --plain"};
    return o;
}

}  // namespace bsdfplot
