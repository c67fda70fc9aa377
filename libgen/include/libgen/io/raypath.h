// Radiance's search for auxiliary files (BSDF XML, function files): as pkgBSDF
// and the renderers find them (spec/pkgbsdf.md §3).
#pragma once

#include <string>

namespace bsdf {

// Names that are absolute or start with '.' or '~' are used as given ('~/'
// expands to $HOME); others are looked up in the RAYPATH directories
// (colon-separated; ".:/usr/local/lib/ray" when unset). Throws InputError when
// the file is not found.
std::string resolve_bsdf_path(const std::string& file);

}  // namespace bsdf
