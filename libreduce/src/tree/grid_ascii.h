// rttree_reduce's ASCII grid input, streamed and parsed in parallel
// (grid_ascii.cpp); internal to grid.cpp's read_grid.
#pragma once

#include <cstdio>
#include <string>

#include <libreduce/tree/grid.h>

namespace bsdf {

// Reads whitespace-separated values into `grid` (read_grid's ASCII case).
GridReadReport read_ascii(std::FILE* in, const std::string& source, Grid& grid, bool strict);

}  // namespace bsdf
