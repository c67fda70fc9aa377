// WINDOW 6 / Radiance BSDF XML -> BsdfDocument (spec/xml-format.md), with libxml2.
//
// Lenient where real files differ (a strict superset of Radiance's reader): UTF-8
// byte order mark, stray text before the first '<' (genBSDF's leaked "Recover
// using:" line), any or no namespace (elements are matched by local name), CRLF,
// keyword text with surrounding white space, commas and/or white space between
// numbers. Strict where data would be wrong: a missing file, malformed XML, a
// root that is not WindowElement, a missing DataDefinition, an unknown
// IncidentDataStructure or angle basis, too few or too many numbers for the
// basis, negative, NaN or infinite values, and bad tree text all throw
// InputError naming the file, the line and the problem.
//
// Every block with a known WavelengthDataDirection is kept, whatever its
// spectrum (Visible, Solar, CIE-X/Y/Z, CIE-u/v, ...); bsdf.h chooses what it uses.
#pragma once

#include <string>
#include <string_view>

#include <libreduce/xml/bsdf_document.h>

namespace bsdf {

// Reads a file. Throws InputError.
BsdfDocument read_bsdf_document(const std::string& path);

// Parses XML text held in memory; `source` names it in messages.
BsdfDocument parse_bsdf_document(std::string_view text, const std::string& source = {});

}  // namespace bsdf
