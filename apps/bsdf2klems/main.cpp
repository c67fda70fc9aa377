// bsdf2klems [-f|-h|-q] [-n spp] [--centre] [--band B] FILE: resamples any BSDF XML file (tensor tree or
// Klems) to a Klems basis and writes the XML (klems.md §11), wrapped like
// Radiance's bsdf2klems: WINDOW 6 template, "File produced by:" comment,
// dimensions in metres, the input's name, manufacturer and geometry.
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

namespace {

struct Bsdf2KlemsConfig {
    std::string input, output;
    bool full = false, half = false, quarter = false, uniform = false, centre = false;
    bsdf::KlemsConversion conversion;
    std::string band = "Visible";
};

std::string fmt_g(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

}  // namespace

int main(int argc, char** argv) {
    Bsdf2KlemsConfig config;
    CLI::App app{"bsdf2klems: resample a BSDF XML file to a Klems matrix basis and write the XML."};
    app.set_help_flag("--help", "print this help and exit");  // -h selects the half basis
    app.add_option("input", config.input, "BSDF XML file (tensor tree or Klems)")->required();
    app.add_flag("-f", config.full, "LBNL/Klems Full basis (145 patches, the default)");
    app.add_flag("-h", config.half, "LBNL/Klems Half basis (73 patches)");
    app.add_flag("-q", config.quarter, "LBNL/Klems Quarter basis (41 patches)");
    app.add_option("-n", config.conversion.samples, "samples per patch pair (default 1024)")->check(CLI::PositiveNumber);
    app.add_flag("--uniform", config.uniform,
                 "average f over uniform patch pairs (Radiance's estimator) instead of sampling the BSDF");
    app.add_flag("--centre,--center", config.centre,
                 "evaluate each incident patch at its centre direction (Theta/Phi) instead of averaging over "
                 "it: the matrix then keeps the source's directional-hemispherical values at the centres");
    app.add_option("--seed", config.conversion.seed, "random seed (default 1)");
    app.add_option("--threads", config.conversion.threads, "worker threads (0: all cores)");
    app.add_option("-o,--output", config.output, "output file (a regular file is written atomically; a device, FIFO or /dev/stdout is streamed); default: standard output");
    app.add_option("--band", config.band, "band to convert: Visible, Solar or NIR (default Visible)");
    CLI11_PARSE(app, argc, argv);
    try {
        if (int(config.full) + int(config.half) + int(config.quarter) > 1)
            throw bsdf::UsageError("choose one of -f, -h, -q");
        config.conversion.basis = config.half ? bsdf::KlemsKind::Half
                                 : config.quarter ? bsdf::KlemsKind::Quarter
                                                  : bsdf::KlemsKind::Full;
        if (config.uniform) config.conversion.method = bsdf::KlemsConversion::Method::Uniform;
        if (config.centre) config.conversion.incidence = bsdf::KlemsConversion::Incidence::PatchCentre;
        const bsdf::Spectrum band = bsdf::parse_spectrum(config.band);
        if (band != bsdf::Spectrum::Visible && band != bsdf::Spectrum::Solar && band != bsdf::Spectrum::NIR)
            throw bsdf::UsageError("--band takes Visible, Solar or NIR, not '" + config.band + "'");
        const bsdf::Bsdf b(bsdf::read_bsdf_document(config.input), band);
        bsdf::BsdfDocument out = b.to_klems(config.conversion);

        // The wrapBSDF call of klems.md §11.
        bsdf::WriteConfig w;
        w.window6 = true;
        w.unit = "meter";
        std::string cmd = "File produced by:";
        for (int k = 0; k < argc; ++k) cmd += std::string(" ") + argv[k];
        w.comments.push_back(cmd);
        const bsdf::MaterialInfo m = out.material;
        out.material = bsdf::MaterialInfo{};
        const double t = m.thickness.value_or(0), wd = m.width.value_or(0), h = m.height.value_or(0);
        if (t > 0) {
            if (wd > 0 && h > 0) w.fields = bsdf::parse_field_assignments("w=" + fmt_g(wd) + ";h=" + fmt_g(h) + ";t=" + fmt_g(t));
            else w.fields = bsdf::parse_field_assignments("t=" + fmt_g(t));
        }
        if (!m.manufacturer.empty()) w.fields.emplace_back("m", m.manufacturer);
        if (!m.name.empty()) w.fields.emplace_back("n", m.name);
        std::vector<std::string> warnings;
        if (config.output.empty()) warnings = bsdf::write_bsdf_document(stdout, out, w);
        else warnings = bsdf::write_bsdf_document_file(config.output, out, w);
        for (const std::string& s : warnings) std::fprintf(stderr, "bsdf2klems: warning: %s\n", s.c_str());
    } catch (const std::exception& e) {
        std::fflush(stdout);
        std::fprintf(stderr, "bsdf2klems: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
