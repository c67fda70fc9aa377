// BsdfDocument -> XML in the exact layout Radiance's wrapBSDF produces
// (spec/xml-format.md §6.1, §7.2, §10-12): the XML declaration, one
// "<!-- comment -->" line per comment, the minimal template (or the WINDOW 6
// template for -W) with the Material fields assigned as wrapBSDF -f does, the
// Geometry element (MGF on one line with the tags), the DataDefinition for the
// basis, and one WavelengthData element per block in document order. Matrices
// are written rows = exiting patches (IncidentDataStructure "Columns"), each
// value as " %.3e", one row per line; trees as rttree_reduce prints them
// (encode_tree) or compactly (WriteConfig::compact_trees). Element text is escaped as ezxml does (& < > and CR).
//
// The layout is printed directly rather than through libxml2's serializer,
// because byte identity with wrapBSDF needs ezxml's escaping and indentation.
#pragma once

#include <cstdio>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <libreduce/xml/bsdf_document.h>

namespace bsdf {

// The genBSDF / wrapBSDF options that shape the document (genbsdf.md §12).
struct WriteConfig {
    bool window6 = false;   // -W: WINDOW 6 template (Thermal fields, empty Name/Manufacturer)
    // -u: unit of Thickness/Width/Height; empty: the document's material.unit.
    std::string unit;
    // -C: comments after the XML declaration, after the document's own comments
    // ("Created by: genBSDF ..."). A comment containing "-->" is a UsageError;
    // any other "--", which XML forbids in a comment, is written as "- -".
    std::vector<std::string> comments;
    // -f: Material field assignments (name, value), applied in order after the
    // document's material; nicknames m n d c ef eb tir eo t h w or full names.
    std::vector<std::pair<std::string, std::string>> fields;
    // Shortest round-trip numbers instead of Radiance's number formats, so that
    // reading the output gives back exactly the values written.
    bool exact_values = false;
    // Tensor trees in a compact text (genbsdf --reduce noise): the same braces
    // and values in the same order, without indentation or blanks inside the
    // braces ("{0.5}"), each value to 6 significant digits ("%.6g": 5e-6
    // relative, below the noise of any leaf), so that a fine tree takes about
    // 40 % of the bytes of the reducer's layout. Radiance's and this project's
    // parsers read both (white space between tokens is free, spec/tensor-tree.md
    // §5). Ignored with exact_values.
    bool compact_trees = false;
    // Write the document's own comments before config.comments.
    bool keep_document_comments = true;
};

// Splits a wrapBSDF -f argument "name=value;name=value" (xml-format.md §10):
// leading blanks before a name are skipped, the name runs to '=' or a blank, the
// value is everything up to the next ';' (blanks kept). Throws UsageError for an
// assignment without '='.
std::vector<std::pair<std::string, std::string>> parse_field_assignments(std::string_view spec);

// Writes the document; returns wrapBSDF's warnings (unknown field names, -W
// fields left unassigned). Throws UsageError for documents that cannot be
// written (no blocks, mixed matrix and tree blocks, a bad unit or comment).
std::vector<std::string> write_bsdf_document(std::ostream& out, const BsdfDocument& doc, const WriteConfig& config);
std::vector<std::string> write_bsdf_document(std::FILE* out, const BsdfDocument& doc, const WriteConfig& config);
// Writes by the output policy (core/output_file.h): a regular file atomically
// (a temporary file in its directory renamed over it), a device or FIFO as a stream. Throws InputError naming the path when it cannot be written.
std::vector<std::string> write_bsdf_document_file(const std::string& path, const BsdfDocument& doc,
                                                  const WriteConfig& config);
std::string bsdf_document_to_string(const BsdfDocument& doc, const WriteConfig& config);

// ezxml's escaping of element text: & < > and CR (xml-format.md §4).
std::string escape_xml_text(std::string_view s);

// The Material tag a wrapBSDF -f name stands for (§10): a nickname (m n d c ef eb
// tir eo t h w) or a full name, any case; nullptr if unknown.
const char* material_field_name(std::string_view name);

}  // namespace bsdf
