// genbsdf's command line (spec/genbsdf.md §1): Radiance genBSDF's options, parsed
// by hand since they are Radiance-style words recognised by their leading
// characters (+f/-forward, -t3 vs -t 3, -dim x0 x1 ...), left to right until the
// first word that is not an option; the rest are inputs. Additions (long
// options): --periodic x|y|xy, --split K, --seed N, --klems full|half|quarter,
// --quiet, -o/--output FILE, --checkpoint DIR, --part K/N, --target-error PCT, --max-photons N,
// --error-report FILE, --reduce percentile|noise, --help.
#pragma once

#include <string>
#include <vector>

#include <libgen/generate/bsdf_output.h>
#include <libgen/generate/generator.h>
#include <libgen/scene/material.h>

namespace bsdf::job {

inline const char* kUsage =
    "Usage: genbsdf [-n Nproc][-c Nsamp][-W][-t{3|4} Nlog2][-t pctcull][-r \"ropts\"]\n"
    "               [-s \"x=string;y=string\"][-dim xmin xmax ymin ymax zmin zmax]\n"
    "               [{+|-}C][{+|-}a][{+|-}f[orward]][{+|-}b[ackward]][{+|-}mgf][{+|-}geom unit]\n"
    "               [--periodic x|y|xy][--split K][--seed N][--klems full|half|quarter][--quiet]\n"
    "               [--checkpoint dir][--part K/N][--band Visible|Solar|NIR|IR file ..][--conductivity K][-o file]\n"
    "               [--target-error pct][--max-photons N][--error-report file][--reduce percentile|noise]\n"
    "               input ..";

// --help: every option in one line with its default, genBSDF's first.
inline const char* kHelp =
    "genbsdf: the BSDF of a complex fenestration system from its geometry, as Radiance's genBSDF\n"
    "computes it (same options, same WINDOW 6 / Radiance XML), traced with Embree on all cores.\n"
    "Inputs: MGF (.mgf, or any name with +mgf), OBJ+MTL (.obj), meshes (.ply .off .stl .om), else Radiance.\n"
    "The device lies at z <= 0 with its room side toward +Z (genBSDF's convention).\n"
    "\n"
    "genBSDF's options:\n"
    "  -c N               photons per incident direction, as genBSDF's samples (default 2000)\n"
    "  -n N               threads (default: all cores; the output does not depend on it)\n"
    "  -t3 G | -t4 G      TensorTree3 / TensorTree4 of 2^G x 2^G cells per hemisphere (default: Klems full; G 4)\n"
    "  -t P               tree culling percentile, rttree_reduce's -t (default 90)\n"
    "  {+|-}forward, {+|-}f   also trace light from outside, -Z (default -f)\n"
    "  {+|-}backward, {+|-}b  trace light from the room, +Z (default +b)\n"
    "  {+|-}C             also write CIE-X/Z (or CIE-u/v) colour blocks (default -C)\n"
    "  {+|-}a             reciprocity averaging of trees (default +a)\n"
    "  {+|-}mgf           read inputs without a known extension as MGF (default -mgf: Radiance)\n"
    "  {+|-}geom UNIT     embed the geometry as MGF, in UNIT (default +geom meter)\n"
    "  -dim x0 x1 y0 y1 z0 z1  the aperture box (default: the scene's bounding box)\n"
    "  -r \"OPTS\"          rcontrib options: Lambertian bounces, reflections, Russian roulette weight\n"
    "                     and specular threshold (defaults -ab 5 -lr -10 -lw 3e-6 -st 0.02, genBSDF's\n"
    "                     rcontrib); others are ignored with a warning; @FILE reads options from FILE,\n"
    "                     as rcontrib does (nested @ files and # comments too)\n"
    "  -s \"a=b;c=d\"       Material fields for wrapBSDF (m n d c ef eb tir eo t h w) (default: none)\n"
    "  -W                 WINDOW 6 template of the Material element (default: Radiance's)\n"
    "\n"
    "Additions:\n"
    "  -o, --output FILE  write the XML to FILE: a regular file atomically, a device, FIFO or\n"
    "                     /dev/stdout as a stream (default: standard output)\n"
    "  --band B FILE      one run per band B (Visible, Solar, NIR or IR), FILE read before the inputs;\n"
    "                     the bands' geometry must agree; IR writes TIR and emissivities (default: one\n"
    "                     Visible run of the inputs)\n"
    "  --conductivity K   ThermalConductivity, W/(m K) (default: none written)\n"
    "  --checkpoint DIR   save finished cells in DIR and resume from it; removed after the output\n"
    "                     is written (default: none)\n"
    "  --part K/N         with --checkpoint: trace part K of N of the incident cells into DIR and write\n"
    "                     nothing; the same command without --part assembles the file from the N parts\n"
    "                     (default: none, the whole run)\n"
    "  --jobs FILE        a task farm: the genbsdf command lines of FILE, one per line, each with its\n"
    "                     own -o, run one after another, the longest first (under mpirun: spread over\n"
    "                     the ranks); a failed line is reported and the others go on (only --quiet\n"
    "                     may go with it; default: none)\n"
    "  mpirun -np R genbsdf ...  one run over R ranks (MPI builds): each traces with -n threads, rank 0\n"
    "                     writes the file, the same bytes as one process; --checkpoint DIR on a shared\n"
    "                     file system resumes with any R\n"
    "  --target-error PCT sample in rounds until the estimated F_rms of every block written is at most\n"
    "                     PCT percent (trees: at the reduced tree's leaves); -c sets the first round,\n"
    "                     later photons go to the incident cells with most error (default: none, -c only)\n"
    "  --max-photons N    cap on the photons of a --target-error run (default: none)\n"
    "  --error-report F   write the error estimates as JSON: per block F_rms, dh_rms, worst dh error;\n"
    "                     per incident cell dh +- sigma and photons (default: none)\n"
    "  --reduce RULE      tree reduction: percentile (rttree_reduce's rule, -t) or noise (from the\n"
    "                     bins' estimated variances, the smallest tree whose expected error is within\n"
    "                     2% of the least achievable)\n"
    "                     (default percentile; noise for a tree with --target-error and no -t)\n"
    "  --periodic x|y|xy  the -dim box is one period of an infinite array (default: none)\n"
    "  --split K          split a photon into K stratified children at a diffusing surface\n"
    "                     (Lambertian ones traced, specular ones thinned); more: less\n"
    "                     reflection noise, fewer photons per second; 0 for plain photons\n"
    "                     (default 16; --target-error chooses it per incident cell after round 1)\n"
    "  --seed N           random seed (default 1)\n"
    "  --klems full|half|quarter  Klems basis (default full)\n"
    "  --quiet            no summary and no progress bar on stderr (default: both, the bar on a terminal)\n"
    "  --help             print this help and exit\n";

struct Usage {
    std::string why;
};

// --band NAME FILE: one run per band, the band's file read before the common inputs.
struct BandOption {
    std::string name;  // Visible, Solar, NIR or IR, as WINDOW spells them
    bsdf::Spectrum spectrum = bsdf::Spectrum::Visible;
    bool ir = false;   // IR: TIR and emissivities only, no blocks
    std::string file;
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
    // --part K/N (with --checkpoint): trace only cells b with b % N == K - 1, into
    // DIR/part-K-of-N, and write no output; the command without --part assembles.
    int part_k = 0, part_n = 0;
    std::string error_report;  // --error-report FILE (JSON)
    bool have_reduce = false;  // --reduce given
    bool have_percentile = false;  // -t given
    std::vector<BandOption> bands;          // --band, in command-line order
    std::string conductivity_text;          // --conductivity K: ThermalConductivity (none without)
    bool have_conductivity = false;
    // -r "-st X": rough lobes with a coefficient at most X are folded into the
    // Lambertian lobe of their side (material.h, kSpecularThreshold).
    double specular_threshold = bsdf::kSpecularThreshold;
    std::vector<std::string> inputs;
    std::vector<std::string> warnings;
};

// The options of argv[1..], or Usage with the reason (empty for --help).
Options parse(int argc, char** argv);

}  // namespace bsdf::job
