// pkgbsdf: BSDF XML with embedded geometry -> Radiance proxy scene (Radiance's
// pkgBSDF, spec/pkgbsdf.md §2-4), geometry extraction as OBJ+MTL or MGF, and the
// reverse packaging of geometry into an existing XML file (§6).
//
//   pkgbsdf [-s] [-i] file.xml ..                 proxy scenes -> <name>.rad (or stdout)
//   pkgbsdf [-s] --obj | --mgf file.xml ..         geometry -> <name>.obj+.mtl / <name>.mgf
//   pkgbsdf --package GEOMETRY [--unit U] [--center] [-f 'w=..;h=..;t=..'] file.xml [-o new.xml]
//
// Every output is complete or absent: text is built in memory, then written to
// stdout in one go or to a file through a temporary file and a rename.
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include <CLI/CLI.hpp>

#include <libgen/package/pkgbsdf.h>
#include <libreduce/core/output_file.h>
#include <libreduce/xml/bsdf_document.h>
#include <libreduce/core/error.h>
#include <libreduce/xml/xml_writer.h>

namespace {

enum class Mode { scene, obj, mgf, package };

struct Config {
    bool to_stdout = false;     // -s
    bool octree = false;        // -i
    bool obj = false, mgf = false;
    std::string package;        // --package GEOMETRY
    std::string unit = "meter"; // --unit
    std::string output;         // -o (packaging)
    bool center = false;        // --center (packaging)
    std::vector<std::string> fields;  // -f "t=..;w=..;h=.." (packaging), in order
    std::vector<std::string> inputs;
    std::string prog;           // argv[0], for the "Produced by" header
};

void warn(const std::string& msg) { std::fprintf(stderr, "pkgbsdf: warning: %s\n", msg.c_str()); }

void write_stdout(const std::string& text) {
    if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0)
        throw bsdf::InputError("write error on standard output");
}

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw bsdf::InputError(bsdf::FileLoc{path, 0}, "cannot open file");
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

bool on_path(const std::string& tool) {
    const char* env = std::getenv("PATH");
    std::string path = env ? env : "/usr/bin:/bin";
    std::size_t start = 0;
    while (start <= path.size()) {
        std::size_t end = path.find(':', start);
        if (end == std::string::npos) end = path.size();
        const std::string dir = end > start ? path.substr(start, end - start) : ".";
        if (::access((dir + "/" + tool).c_str(), X_OK) == 0) return true;
        start = end + 1;
    }
    return false;
}

// -i: the geometry compiled by Radiance's oconv into <name>.oct (pkgbsdf.md §4.2).
void make_octree(const std::string& name, const std::string& radiance) {
    if (!on_path("oconv")) throw bsdf::InputError("-i needs Radiance's oconv on the PATH (not found)");
    const std::string oct = name + ".oct";
    const std::string rad = "." + name + ".pkgbsdf-tmp.rad", tmp = "." + name + ".pkgbsdf-tmp.oct";
    bsdf::write_output_file(rad, radiance);
    const std::string cmd = "oconv -f " + shell_quote(rad) + " > " + shell_quote(tmp);
    const int st = std::system(cmd.c_str());
    std::remove(rad.c_str());
    const int rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    if (rc != 0) {
        std::remove(tmp.c_str());
        throw bsdf::InputError("oconv failed making '" + oct + "' (status " + std::to_string(rc) + ")");
    }
    if (std::rename(tmp.c_str(), oct.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw bsdf::InputError(bsdf::FileLoc{oct, 0}, "cannot write");
    }
}

void convert_scene(const Config& c, const std::string& input) {
    const std::string path = bsdf::resolve_bsdf_path(input);
    const bsdf::ProxySource src = bsdf::read_proxy_source(path);
    if (!src.has_geometry)
        std::fprintf(stderr, "pkgbsdf: %s: no geometry in the file; writing the proxy surface only\n", input.c_str());
    else if (!(src.thickness > 1e-6))
        warn(input + ": the file has geometry but zero thickness; the proxy cannot hide it");
    std::string text = bsdf::proxy_scene_text(src, bsdf::proxy_faces(src), c.prog);
    if (src.has_geometry) {
        const std::string rad = bsdf::mgf_to_radiance(src.mgf_metres, input + " (Geometry)", warn);
        if (c.octree) {
            make_octree(src.name, rad);
            text += "void instance " + src.name + "_g\n1 " + src.name + ".oct\n0\n0\n\n";
        } else {
            text += rad;
        }
    }
    if (c.to_stdout) write_stdout(text);
    else bsdf::write_output_file(src.name + ".rad", text);
}

void extract_geometry(const Config& c, const std::string& input) {
    const std::string path = bsdf::resolve_bsdf_path(input);
    const bsdf::ProxySource src = bsdf::read_proxy_source(path, false);
    if (!src.has_geometry) throw bsdf::InputError(bsdf::FileLoc{input, 0}, "no geometry in the file to extract");
    if (c.mgf) {
        if (src.mgf_unit != "meter")
            warn(input + ": the MGF is written as stored, in " + src.mgf_unit + "s (not metres)");
        std::string text = src.mgf;
        if (!text.empty() && text.back() != '\n') text += '\n';
        bsdf::summarize_mgf(src.mgf_metres, input + " (Geometry)", warn);  // malformed MGF is an error here too
        if (c.to_stdout) write_stdout(text);
        else bsdf::write_output_file(src.name + ".mgf", text);
        return;
    }
    const std::string mtl = src.name + ".mtl";
    const bsdf::ObjText t = bsdf::mgf_to_obj(src.mgf_metres, input + " (Geometry)", c.to_stdout ? "" : mtl, warn);
    if (c.to_stdout) {
        write_stdout(t.obj);
    } else {
        bsdf::write_output_file(mtl, t.mtl);
        bsdf::write_output_file(src.name + ".obj", t.obj);
    }
}

int package(const Config& c) {
    if (c.inputs.size() != 1) throw bsdf::UsageError("--package takes exactly one XML file");
    const std::string& xml = c.inputs[0];
    bsdf::PackageRequest req;
    req.unit = bsdf::canonical_unit(c.unit);
    const double f = bsdf::unit_factor(req.unit);
    for (const std::string& spec : c.fields)
        for (auto& a : bsdf::parse_field_assignments(spec)) req.fields.push_back(std::move(a));
    bsdf::EmbeddableGeometry g = bsdf::geometry_for_embedding(c.package, f, warn);
    if (c.center) bsdf::center_in_xy(g, f);
    req.mgf = g.mgf;
    const std::string path = bsdf::resolve_bsdf_path(xml);
    const bsdf::PackageResult r = bsdf::package_geometry(read_text(path), path, req);
    for (const std::string& w : r.warnings) warn(xml + ": " + w);
    for (const std::string& w : bsdf::check_geometry_box(g.summary, r.width, r.height, r.thickness))
        warn(c.package + ": " + w + " (pkgbsdf.md §6: the proxies will not line up)");
    if (c.output.empty()) write_stdout(r.xml);
    else bsdf::write_output_file(c.output, r.xml);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    Config c;
    c.prog = argv[0];
    CLI::App app{"pkgbsdf: BSDF XML with embedded geometry -> Radiance scene with BSDF proxy surfaces"};
    app.add_flag("-s", c.to_stdout, "write to standard output (one input only)");
    app.add_flag("-i", c.octree, "compile the geometry into <name>.oct (Radiance oconv) and reference it by instance");
    auto* obj = app.add_flag("--obj", c.obj, "extract the geometry as <name>.obj + <name>.mtl (metres)");
    auto* mgf = app.add_flag("--mgf", c.mgf, "extract the embedded MGF as stored, to <name>.mgf");
    auto* pkg = app.add_option("--package", c.package, "embed this MGF, OBJ or Radiance geometry into the XML file");
    app.add_option("--unit", c.unit, "unit of the packaged geometry: meter, foot, inch, centimeter, millimeter")
        ->capture_default_str();
    app.add_option("-f", c.fields, "with --package: wrapBSDF Material assignments 'w=..;h=..;t=..' (in --unit)")
        ->expected(1)
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    app.add_flag("--center", c.center, "centre the packaged geometry on the Z axis in x and y, as genBSDF does");
    app.add_option("-o", c.output, "output XML file of --package (default: standard output)");
    app.add_option("files", c.inputs, "BSDF XML files");
    obj->excludes(mgf);
    pkg->excludes(obj)->excludes(mgf);
    CLI11_PARSE(app, argc, argv);

    try {
        if (!c.package.empty()) return package(c);
        if (c.inputs.empty()) throw bsdf::UsageError("missing XML input");
        if (c.to_stdout && c.inputs.size() > 1) throw bsdf::UsageError("cannot send multiple BSDFs to stdout");
        if (c.octree && (c.obj || c.mgf)) throw bsdf::UsageError("-i makes a Radiance scene; not with --obj or --mgf");
        if (!c.output.empty()) throw bsdf::UsageError("-o is for --package; scenes are written to <name>.rad or -s");
        if (c.center || !c.fields.empty()) throw bsdf::UsageError("--center and -f are for --package");
        if (c.unit != "meter") throw bsdf::UsageError("--unit is for --package (embedded geometry carries its own unit)");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pkgbsdf: error: %s\n", e.what());
        return 1;
    }

    int status = 0;
    for (const std::string& input : c.inputs) {
        try {
            if (!bsdf::has_xml_extension(input)) throw bsdf::UsageError("input does not end in '.xml'");
            if (c.obj || c.mgf) extract_geometry(c, input);
            else convert_scene(c, input);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "pkgbsdf: error: %s\n", e.what());
            std::fprintf(stderr, "pkgbsdf: conversion of '%s' failed\n", input.c_str());
            status = 1;
        }
    }
    return status;
}
