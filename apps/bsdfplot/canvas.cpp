#include "canvas.h"

#include <cctype>
#include <memory>
#include <stdexcept>

#include <cairo-pdf.h>
#include <cairo-svg.h>

namespace bsdfplot {

namespace {

struct SurfaceDeleter {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
    void operator()(cairo_t* c) const { cairo_destroy(c); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

cairo_status_t append(void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
}

void check(cairo_status_t st, const char* what) {
    if (st != CAIRO_STATUS_SUCCESS) throw std::runtime_error(std::string(what) + ": " + cairo_status_to_string(st));
}

std::string xml_escaped(const std::string& s) {
    std::string r;
    for (char c : s) {
        switch (c) {
            case '&': r += "&amp;"; break;
            case '<': r += "&lt;"; break;
            case '>': r += "&gt;"; break;
            case '"': r += "&quot;"; break;
            default: r += c;
        }
    }
    return r;
}

}  // namespace

std::optional<Format> format_of(const std::string& path) {
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return std::nullopt;
    std::string ext = path.substr(dot + 1);
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    if (ext == "png") return Format::png;
    if (ext == "svg") return Format::svg;
    if (ext == "pdf") return Format::pdf;
    return std::nullopt;
}

std::string render_page(Format format, int width, int height, const PageText& text,
                        const std::function<void(cairo_t*)>& draw) {
    std::string bytes;
    Surface surface;
    switch (format) {
        case Format::png: surface.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height)); break;
        case Format::svg: surface.reset(cairo_svg_surface_create_for_stream(append, &bytes, width, height)); break;
        case Format::pdf:
            surface.reset(cairo_pdf_surface_create_for_stream(append, &bytes, width, height));
            cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_TITLE, text.title.c_str());
            cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_SUBJECT, text.description.c_str());
            cairo_pdf_surface_set_metadata(surface.get(), CAIRO_PDF_METADATA_CREATOR, "bsdfplot");
            break;
    }
    check(cairo_surface_status(surface.get()), "cannot create the page");
    {
        Context cr(cairo_create(surface.get()));
        draw(cr.get());
        check(cairo_status(cr.get()), "drawing failed");
    }
    if (format == Format::png) {
        cairo_surface_flush(surface.get());
        check(cairo_surface_write_to_png_stream(surface.get(), append, &bytes), "cannot encode the PNG");
        return bytes;
    }
    cairo_surface_finish(surface.get());
    check(cairo_surface_status(surface.get()), "cannot write the page");
    if (format == Format::svg) {
        const std::size_t svg = bytes.find("<svg");
        const std::size_t end = svg == std::string::npos ? svg : bytes.find('>', svg);
        if (end != std::string::npos)
            bytes.insert(end + 1, "\n<title>" + xml_escaped(text.title) + "</title>\n<desc>" +
                                      xml_escaped(text.description) + "</desc>");
    }
    return bytes;
}

}  // namespace bsdfplot
