// bsdfplot's command line, parsed by hand (as genbsdf's) so that --in takes
// exactly two numbers per occurrence and every usage error is one line with exit
// status 2.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "canvas.h"
#include "slice.h"

namespace bsdfplot {

extern const char* const kHelp;

// A command line that cannot be run as given; `why` is empty for --help.
struct Usage {
    std::string why;
};

struct Options {
    std::string input, output;
    Format format = Format::png;  // --format, else OUT's extension
    std::optional<std::string> block;  // tf | tb | rf | rb
    std::optional<std::string> band;
    std::vector<Angles> incident;      // empty: normal incidence
    bool grid = false, hemispherical = false, cells = false, linear = false, plain = false;
    bool describe = false, verbose = false;
    int size = 640;
};

// The options of argv[1..]; throws Usage.
Options parse_options(int argc, char** argv);

}  // namespace bsdfplot
