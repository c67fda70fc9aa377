// genbsdf's command line (spec/genbsdf.md §1): Radiance genBSDF's options, parsed
// by hand since they are Radiance-style words recognised by their leading
// characters (+f/-forward, -t3 vs -t 3, -dim x0 x1 ...), left to right until the
// first word that is not an option; the rest are inputs. Additions (long
// options): --periodic x|y|xy, --split K, --seed N, --klems full|half|quarter,
// --quiet, -o/--output FILE, --checkpoint DIR, --help.
#pragma once

#include <string>
#include <vector>

#include <libgen/generate/bsdf_output.h>
#include <libgen/generate/generator.h>

namespace genbsdf {

inline const char* kUsage =
    "Usage: genbsdf [-n Nproc][-c Nsamp][-W][-t{3|4} Nlog2][-t pctcull][-r \"ropts\"]\n"
    "               [-s \"x=string;y=string\"][-dim xmin xmax ymin ymax zmin zmax]\n"
    "               [{+|-}C][{+|-}a][{+|-}f[orward]][{+|-}b[ackward]][{+|-}mgf][{+|-}geom unit]\n"
    "               [--periodic x|y|xy][--split K][--seed N][--klems full|half|quarter][--quiet]\n"
    "               [--checkpoint dir][-o file]\n"
    "               input ..";

struct Usage {
    std::string why;
};

struct Options {
    bsdf::GenerateConfig gen;
    bsdf::PackageConfig pkg;
    bool colour = false;
    bool mgf_input = false;
    bool have_dim = false;
    double dim[6] = {0, 0, 0, 0, 0, 0};
    bool quiet = false;
    std::string output;
    std::string checkpoint;  // --checkpoint DIR (checkpoint.h)
    std::vector<std::string> inputs;
    std::vector<std::string> warnings;
};

// The options of argv[1..], or Usage with the reason (empty for --help).
Options parse(int argc, char** argv);

}  // namespace genbsdf
