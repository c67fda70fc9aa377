// One genbsdf run from its options to the XML and the error report (issue 21):
// the bands' scenes read and compared, the aperture box, the embedded geometry,
// each band traced (resuming from a checkpoint), the error estimates and their
// XML comment, the thermal-IR figures of --band IR, the document written or
// returned. The genbsdf tool and the Python package fastbsdf call the same
// code, so the same options give the same bytes; the tool adds only its
// progress bar and its summary on stderr.
#pragma once

#include <libgen/trace/openness.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <libgen/generate/bsdf_output.h>
#include <libgen/generate/generator.h>
#include <libgen/job/genbsdf_options.h>
#include <libgen/scene/scene.h>

namespace bsdf::job {

// One traced band: its scene (the band's file, then the common inputs), result
// and error estimates. Without --band there is one, Visible.
struct BandRun {
    std::string name = "Visible";
    Spectrum spectrum = Spectrum::Visible;
    bool ir = false;
    std::string file;  // the band's own file (empty without --band)
    Scene scene;
    GenerateResult result;
    std::vector<BlockError> errors;
    // The Y trees of the last error estimate (trees only), written as they are.
    std::vector<TensorTree> y_trees;
};

// --band IR (WINDOW's thermal-IR properties of the layer): the hemispherical
// transmittance TIR (the mean of the two sides', equal by reciprocity) and each
// side's emissivity 1 - T - R, hemispherically averaged, with standard errors.
struct ThermalIr {
    double tir = 0, tir_error = 0, front = 0, front_error = 0, back = 0, back_error = 0;
};

struct JobHooks {
    std::function<void(const std::string&)> warn;  // each warning, one line
    std::function<void(const std::string&)> note;  // information (resumed cells), unless quiet
    // A band's tracing starts: the counter generate() advances, the photons
    // planned, those resumed from a checkpoint and a label; what it returns is
    // kept until the band is traced (the tool's progress bar).
    std::function<std::shared_ptr<void>(std::atomic<std::uint64_t>& done, std::uint64_t total,
                                        std::uint64_t resumed, const std::string& label)>
        start_band;
    // After each round of a --target-error run: photons planned in all, and the
    // estimate against the target as text.
    std::function<void(std::uint64_t total, const std::string& status)> round;
    const std::atomic<bool>* cancel = nullptr;  // GenerateConfig::cancel
    bool keep_xml = false;  // return the XML in JobResult::xml instead of writing Options::output
};

struct JobResult {
    std::vector<BandRun> bands;
    bool have_ir = false;
    ThermalIr ir;
    // The open fraction at normal incidence (trace/openness.h), written as
    // PermeabilityFactor (and EffectiveOpennessFraction with -W) where -s eo= or
    // pf= does not give them; `openness_given` when -s gives every one written.
    Openness openness;
    bool openness_given = false;
    std::string xml;  // JobHooks::keep_xml
    std::string command;  // the "Created by: genBSDF" command (join_args)
};

// The original arguments (argv[1..]) joined by single spaces, less "-n N",
// "--quiet", "-o FILE", "--checkpoint DIR" and "--error-report FILE": the
// command written into the file and the one a checkpoint must match.
std::string join_args(const std::vector<std::string>& args);

// Runs the options (parse()'s); throws InputError / UsageError before tracing
// for bad inputs, Cancelled when hooks.cancel was set. Writes Options::output
// (standard output when empty) and Options::error_report unless keep_xml.
JobResult run(Options& o, const std::string& command, const JobHooks& hooks);

// --error-report's JSON of a run.
std::string error_report(const JobResult& r);

// Names and figures the summary prints.
std::string block_name(const BlockError& e);
std::string percent(double fraction);
const char* basis_name(const GenerateConfig& c);
// Why a tree block still stores zeros (BlockError::zero_leaves), after ": ".
const char* zero_reason(const BlockError& e, bool diffuse);

}  // namespace bsdf::job
