// Pages drawn with Cairo and written as PNG, SVG or PDF (chosen by the output
// file's extension). The page is rendered into memory and written with
// bsdf::write_output_file (libreduce/core/output_file.h), so a failed run never
// leaves a partial file.
//
// Cairo draws text as glyph outlines in SVG and PDF; so that the words on a page
// can be read back, the SVG carries the page's title and description as <title>
// and <desc> elements, and the PDF as its Title and Subject metadata.
#pragma once

#include <functional>
#include <optional>
#include <string>

#include <cairo.h>

namespace bsdfplot {

enum class Format { png, svg, pdf };

// The format for a file name's extension (case-insensitive), if known.
std::optional<Format> format_of(const std::string& path);

struct PageText {
    std::string title, description;
};

// Draws a page of width x height pixels (points for SVG and PDF) with `draw` and
// returns the file's bytes. Throws std::runtime_error with Cairo's message when
// Cairo fails.
std::string render_page(Format format, int width, int height, const PageText& text,
                        const std::function<void(cairo_t*)>& draw);

}  // namespace bsdfplot
