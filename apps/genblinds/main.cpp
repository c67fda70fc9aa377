// genblinds: venetian blinds (flat or curved slats) as MGF or OBJ for genbsdf.
// Not Radiance's genblinds command line: options are named; see --help.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <libgen/scene/blinds.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/obj_writer.h>
#include <libreduce/core/output_file.h>
#include <libreduce/xml/bsdf_document.h>
#include <libreduce/core/error.h>

namespace {

struct Config {
    bsdf::BlindSpec spec;
    std::string output;  // empty: stdout
    std::string format;  // mgf | obj; default from the output's extension
    std::string unit = "meter";
    double rd = 0.7, rs = 0, rs_a = 0, td = 0;
    std::string sweep;    // --sweep A:B:STEP (tilts)
    std::string jobs;     // --jobs FILE: genbsdf's task farm (job_farm.h)
    std::string genbsdf = "-c 2000 +f +b";  // --genbsdf "OPTS": the options of each job
};

// "A:B:STEP" -> the tilts A, A + STEP, ... up to B (within 1e-9 of it).
std::vector<double> sweep_tilts(const std::string& text) {
    double a = 0, b = 0, step = 0;
    char tail = 0;
    if (std::sscanf(text.c_str(), "%lf:%lf:%lf%c", &a, &b, &step, &tail) != 3 || !(step > 0) || b < a ||
        (b - a) / step > 10000)
        throw bsdf::UsageError("--sweep takes FIRST:LAST:STEP in degrees, STEP > 0 and LAST >= FIRST, not '" + text +
                               "'");
    std::vector<double> t;
    for (int k = 0; a + k * step <= b + 1e-9; ++k) t.push_back(a + k * step);
    return t;
}

// A path as one word of a jobs line (job_farm.h splits as a shell does).
std::string job_word(const std::string& p) {
    std::string q = "'";
    for (char c : p) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

}  // namespace

int main(int argc, char** argv) {
    Config c;
    CLI::App app{"genblinds: venetian blinds for genbsdf (slats along X, stacked along Y, device at z <= 0)"};
    app.add_option("-w,--width", c.spec.slat_width, "slat width (chord of the cross-section)")->capture_default_str();
    app.add_option("-p,--pitch", c.spec.pitch, "distance between slats")->capture_default_str();
    app.add_option("-t,--tilt", c.spec.tilt_deg, "tilt in degrees: 0 open, 90 closed, > 0 room-side edge down")
        ->capture_default_str();
    app.add_option("-r,--radius", c.spec.curvature_radius, "curvature radius, 0 for flat slats (crown up)")
        ->capture_default_str();
    app.add_option("--facets", c.spec.facets, "facets per curved slat")->capture_default_str();
    app.add_option("-n,--slats", c.spec.slats, "number of slats")->capture_default_str();
    app.add_option("-l,--length", c.spec.length, "slat length along X")->capture_default_str();
    app.add_option("--name", c.spec.material_name, "material name")->capture_default_str();
    app.add_option("--rd", c.rd, "diffuse (Lambertian) reflectance of the slats")->capture_default_str();
    app.add_option("--rs", c.rs, "specular reflectance")->capture_default_str();
    app.add_option("--roughness", c.rs_a, "RMS slope of the specular reflection")->capture_default_str();
    app.add_option("--td", c.td, "diffuse transmittance")->capture_default_str();
    app.add_option("-u,--unit", c.unit, "unit of the lengths: meter, centimeter, millimeter, foot, inch")
        ->capture_default_str();
    app.add_option("-f,--format", c.format, "mgf or obj (default: from -o, else mgf)");
    app.add_option("-o,--output", c.output, "output file (OBJ also writes <name>.mtl); default stdout");
    app.add_option("--sweep", c.sweep,
                   "FIRST:LAST:STEP: one model per tilt (degrees), each -o's name with _t<tilt> before its "
                   "extension; with --jobs, the genbsdf task farm of the sweep");
    app.add_option("--jobs", c.jobs,
                   "with --sweep: write genbsdf's jobs file (one command line per tilt, for genbsdf --jobs FILE)");
    app.add_option("--genbsdf", c.genbsdf, "with --jobs: the genbsdf options of every job")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    try {
        c.spec.meters_per_unit = bsdf::unit_factor(bsdf::canonical_unit(c.unit));
        c.spec.material.rd = c.rd;
        c.spec.material.rs = c.rs;
        c.spec.material.rs_a = c.rs_a;
        c.spec.material.td = c.td;
        if (c.rd < 0 || c.rs < 0 || c.td < 0 || c.rd + c.rs + c.td > 1)
            throw bsdf::UsageError("reflectances and transmittance must be >= 0 and sum to at most 1");
        std::string format = c.format;
        if (format.empty()) format = c.output.size() > 4 && c.output.substr(c.output.size() - 4) == ".obj" ? "obj" : "mgf";
        if (format != "mgf" && format != "obj") throw bsdf::UsageError("format must be mgf or obj");
        if (!c.jobs.empty() && c.sweep.empty()) throw bsdf::UsageError("--jobs needs --sweep");
        std::vector<double> tilts{c.spec.tilt_deg};
        if (!c.sweep.empty()) {
            if (c.output.empty()) throw bsdf::UsageError("--sweep needs -o NAME.mgf (or .obj): the models' name");
            tilts = sweep_tilts(c.sweep);
        }
        std::string jobs_text = "# genbsdf --jobs " + c.jobs + ": the tilts " + c.sweep + " of genblinds' blinds\n";
        const std::string base = c.output;
        for (double tilt : tilts) {
            c.spec.tilt_deg = tilt;
            if (!c.sweep.empty()) {
                char tag[32];
                std::snprintf(tag, sizeof tag, "_t%g", tilt);
                const std::filesystem::path b(base);
                c.output = (b.parent_path() / (b.stem().string() + tag + b.extension().string())).string();
                jobs_text += "genbsdf " + c.genbsdf + " -o " +
                             job_word(std::filesystem::path(c.output).replace_extension(".xml").string()) + " " +
                             job_word(c.output) + "\n";
            }
            const bsdf::Scene scene = bsdf::make_blinds(c.spec);
            std::ostringstream about;
            about << "genblinds -w " << c.spec.slat_width << " -p " << c.spec.pitch << " -t " << c.spec.tilt_deg << " -r "
                  << c.spec.curvature_radius << " -n " << c.spec.slats << " -l " << c.spec.length << " -u " << c.unit
                  << "\nopen fraction at normal incidence: " << bsdf::blind_open_fraction(c.spec)
                  << " (infinite array: " << bsdf::blind_open_fraction_infinite(c.spec) << ")";
            // Built in memory and written by the output policy (output_file.h): no
            // partial regular file on failure.
            std::ostringstream out;
            std::string mtl_name, mtl_text;
            if (format == "mgf") {
                bsdf::MgfWriteOptions o;
                o.comment = about.str();
                bsdf::write_mgf(out, scene, o);
            } else {
                if (!c.output.empty()) {
                    mtl_name = std::filesystem::path(c.output).replace_extension(".mtl").string();
                    std::ostringstream m;
                    bsdf::write_mtl(m, scene);
                    mtl_text = m.str();
                }
                std::istringstream lines(about.str());
                for (std::string l; std::getline(lines, l);) out << "# " << l << '\n';
                const auto slash = mtl_name.find_last_of('/');
                bsdf::write_obj(out, scene, slash == std::string::npos ? mtl_name : mtl_name.substr(slash + 1));
            }
            if (c.output.empty()) {
                std::cout << out.str() << std::flush;
                if (!std::cout) throw bsdf::InputError("write error on standard output");
            } else {
                if (!mtl_name.empty()) bsdf::write_output_file(mtl_name, mtl_text);
                bsdf::write_output_file(c.output, out.str());
            }
        }
        if (!c.jobs.empty()) bsdf::write_output_file(c.jobs, jobs_text);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "genblinds: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
