// bsdfplot FILE.xml -o OUT.png|svg|pdf: pictures of a BSDF XML file (plot.h);
// see --help (options.cpp) for the conventions.
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/core/output_file.h>
#include <libreduce/xml/xml_reader.h>

#include "canvas.h"
#include "options.h"
#include "plot.h"

namespace {

using namespace bsdfplot;
using bsdf::Spectrum;

bool is_chroma(Spectrum s) {
    return s == Spectrum::CieX || s == Spectrum::CieZ || s == Spectrum::CieU || s == Spectrum::CieV;
}

// --band, else Visible (or CIE-Y, which stands for it) when present, else the
// band of the first block that is not a colour channel.
Spectrum choose_band(const bsdf::BsdfDocument& doc, const Options& o) {
    if (o.band) {
        const Spectrum s = bsdf::parse_spectrum(*o.band);
        if (s == Spectrum::Other) throw Usage{"--band: unknown band '" + *o.band + "' (Visible, Solar, NIR, CIE-X, ...)"};
        return s;
    }
    for (const bsdf::DataBlock& b : doc.blocks)
        if (b.spectrum == Spectrum::Visible || b.spectrum == Spectrum::CieY) return Spectrum::Visible;
    for (const bsdf::DataBlock& b : doc.blocks)
        if (!is_chroma(b.spectrum)) return b.spectrum;
    return Spectrum::Visible;  // Bsdf then says that nothing is usable
}

std::string band_label(const bsdf::Bsdf& b) {
    if (b.spectrum() != Spectrum::Other) return std::string(bsdf::spectrum_keyword(b.spectrum()));
    for (const bsdf::DataBlock& d : b.document().blocks)
        if (d.spectrum == Spectrum::Other) return d.wavelength;
    return "other";
}

// --block, else the first of tf, tb, rf, rb that the band has.
bsdf::BlockDirection choose_block(const bsdf::Bsdf& b, const Options& o) {
    using bsdf::BlockDirection;
    const std::string band = band_label(b);
    if (o.block) {
        const BlockDirection d = *parse_block(*o.block);
        if (!b.has_block(d)) {
            std::string have;
            for (BlockDirection e : {BlockDirection::TransmissionBack, BlockDirection::TransmissionFront,
                                     BlockDirection::ReflectionBack, BlockDirection::ReflectionFront})
                if (b.has_block(e)) have += (have.empty() ? "" : ", ") + std::string(block_name(e));
            throw bsdf::InputError(bsdf::FileLoc{o.input, 0}, "no " + *o.block + " block (XML \"" +
                                                                   std::string(bsdf::direction_name(d)) + "\") for " +
                                                                   band + "; the file has " + have);
        }
        return d;
    }
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::TransmissionFront,
                             BlockDirection::ReflectionBack, BlockDirection::ReflectionFront})
        if (b.has_block(d)) return d;
    throw bsdf::InputError(bsdf::FileLoc{o.input, 0}, "no " + band + " block");
}

std::string one_line(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return s;
}

// Cairo's failures name no file: say which page they were drawing.
std::string render(const Options& o, int width, int height, const PageText& text,
                   const std::function<void(cairo_t*)>& draw) {
    try {
        return render_page(o.format, width, height, text, draw);
    } catch (const std::runtime_error& e) {
        throw std::runtime_error(o.output + ": " + e.what());
    }
}

int run(const Options& o) {
    // The Bsdf keeps its own copy of the document: the one read is not kept.
    const bsdf::Bsdf b = [&] {
        const bsdf::BsdfDocument doc = bsdf::read_bsdf_document(o.input);
        return bsdf::Bsdf(doc, choose_band(doc, o));
    }();
    const std::size_t slash = o.input.find_last_of('/');
    const std::string file_label = slash == std::string::npos ? o.input : o.input.substr(slash + 1);
    const std::string band = band_label(b);
    std::string bytes;
    if (o.hemispherical) {
        const DirectionalFigure fig = directional_figure(b, DirectionalView{file_label, band, o.size});
        if (o.describe) {
            std::printf("page %d %d\n", fig.layout.width, fig.layout.height);
            for (std::size_t k = 0; k < fig.layout.plots.size(); ++k) {
                const Rect& r = fig.layout.plots[k];
                std::printf("plot %zu %.17g %.17g %.17g %.17g\n", k, r.x, r.y, r.w, r.h);
            }
        }
        if (o.verbose)
            for (const DirectionalCurve& c : fig.curves) {
                std::fprintf(stderr, "bsdfplot: %s: %s side %+d phi %g:", file_label.c_str(),
                             c.transmission ? "T" : "R", c.side, c.phi);
                for (std::size_t i = 0; i < c.theta.size(); i += 30)
                    std::fprintf(stderr, " %g:%.6g", c.theta[i], c.value[i]);
                std::fprintf(stderr, "\n");
            }
        if (o.output.empty()) return 0;
        bytes = render(o, fig.layout.width, fig.layout.height, fig.text,
                       [&](cairo_t* cr) { draw_directional_figure(cr, fig); });
    } else {
        HemisphereView view;
        view.file_label = file_label;
        view.band_label = band;
        view.block = choose_block(b, o);
        view.incident = o.incident;
        view.log = !o.linear;
        view.cells = o.cells;
        view.plain = o.plain;
        view.width = o.size;
        const HemisphereFigure fig = hemisphere_figure(b, view);
        if (o.describe) {
            std::printf("page %d %d\n", fig.layout.width, fig.layout.height);
            for (std::size_t k = 0; k < fig.layout.disks.size(); ++k) {
                const DiskLayout& d = fig.layout.disks[k];
                std::printf("disk %zu centre %.17g %.17g radius %.17g\n", k, d.cx, d.cy, d.radius);
            }
        }
        if (o.verbose) {
            for (const HemispherePanel& p : fig.panels)
                std::fprintf(stderr, "bsdfplot: %s: block %s, band %s, in %.17g %.17g: min %.17g max %.17g "
                             "min_positive %.17g\n", file_label.c_str(), std::string(block_name(view.block)).c_str(),
                             band.c_str(), p.angles.theta, p.angles.phi, p.raster.min, p.raster.max,
                             p.raster.min_positive);
            std::fprintf(stderr, "bsdfplot: %s: %s\n", file_label.c_str(), fig.text.description.c_str());
        }
        if (o.output.empty()) return 0;
        bytes = render(o, fig.layout.width, fig.layout.height, fig.text,
                       [&](cairo_t* cr) { draw_hemisphere_figure(cr, fig); });
    }
    bsdf::write_output_file(o.output, bytes);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(parse_options(argc, argv));
    } catch (const Usage& u) {
        if (u.why.empty()) {
            std::fputs(kHelp, stdout);
            return 0;
        }
        std::fflush(stdout);
        std::fprintf(stderr, "bsdfplot: error: %s\n", one_line(u.why).c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fflush(stdout);
        std::fprintf(stderr, "bsdfplot: error: %s\n", one_line(e.what()).c_str());
        return 1;
    }
}
