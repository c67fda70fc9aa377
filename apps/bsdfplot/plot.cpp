#include "plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <memory>

namespace bsdfplot {

using bsdf::BlockDirection;
using bsdf::Point2;

namespace {

constexpr double kDeg = bsdf::kPi / 180.0;

std::string format(const char* fmt, double a) {
    char buf[64];
    std::snprintf(buf, sizeof buf, fmt, a);
    return buf;
}

std::string angles_label(Angles a) {
    return "\u03b8 " + format("%g", a.theta) + "\u00b0  \u03c6 " + format("%g", a.phi) + "\u00b0";
}

std::string block_label(BlockDirection d) {
    std::string what;
    switch (d) {
        case BlockDirection::TransmissionBack: what = "light from +Z to \u2212Z"; break;
        case BlockDirection::TransmissionFront: what = "light from \u2212Z to +Z"; break;
        case BlockDirection::ReflectionBack: what = "+Z side reflection"; break;
        case BlockDirection::ReflectionFront: what = "\u2212Z side reflection"; break;
    }
    return std::string(block_name(d)) + " (XML " + std::string(bsdf::direction_name(d)) + "): " + what;
}

// ------------------------------------------------------------------ text

enum class Align { left, centre, right };

struct Font {
    double size = 11;
    bool bold = false;
    bool halo = false;  // white text on a dark outline, legible over the colour map
};

// Draws `s` with its reference point at `at`: horizontally by `h`, vertically
// centred on the digits' height when `middle`, else on the baseline.
void text(cairo_t* cr, const std::string& s, PagePoint at, Font f, Align h = Align::left, bool middle = false) {
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           f.bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, f.size);
    cairo_text_extents_t te;
    cairo_text_extents(cr, s.c_str(), &te);
    double x = at.x - te.x_bearing;
    if (h == Align::centre) x = at.x - te.x_bearing - te.width / 2;
    if (h == Align::right) x = at.x - te.x_bearing - te.width;
    const double y = middle ? at.y + 0.36 * f.size : at.y;
    cairo_save(cr);
    cairo_move_to(cr, x, y);
    if (f.halo) {
        cairo_text_path(cr, s.c_str());
        cairo_set_source_rgba(cr, 0, 0, 0, 0.75);
        cairo_set_line_width(cr, f.size * 0.25);
        cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
        cairo_stroke_preserve(cr);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_fill(cr);
    } else {
        cairo_show_text(cr, s.c_str());
    }
    cairo_restore(cr);
}

void set_rgb(cairo_t* cr, Rgb c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

// ------------------------------------------------------------------ marks

enum class MarkShape { circle, cross, triangle };

// White marks with a black edge: visible on every colour of the map.
void mark(cairo_t* cr, PagePoint p, MarkShape shape, double u) {
    const double s = 5.5 * u;
    auto path = [&] {
        switch (shape) {
            case MarkShape::circle:
                cairo_new_sub_path(cr);
                cairo_arc(cr, p.x, p.y, s, 0, 2 * bsdf::kPi);
                break;
            case MarkShape::cross:
                cairo_move_to(cr, p.x - s, p.y);
                cairo_line_to(cr, p.x + s, p.y);
                cairo_move_to(cr, p.x, p.y - s);
                cairo_line_to(cr, p.x, p.y + s);
                break;
            case MarkShape::triangle:
                cairo_move_to(cr, p.x, p.y - s);
                cairo_line_to(cr, p.x + 0.87 * s, p.y + 0.5 * s);
                cairo_line_to(cr, p.x - 0.87 * s, p.y + 0.5 * s);
                cairo_close_path(cr);
                break;
        }
    };
    cairo_save(cr);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    path();
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 3.2 * u);
    cairo_stroke(cr);
    path();
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, 1.4 * u);
    cairo_stroke(cr);
    cairo_restore(cr);
}

// ------------------------------------------------------------------ hemisphere panels

// The value raster as an image, painted pixel for pixel (no smoothing), so that a
// PNG's pixel holds exactly the colour of the value sampled at its centre.
void paint_raster(cairo_t* cr, const SliceRaster& r, const ColourScale& scale) {
    if (r.width <= 0 || r.height <= 0) return;
    cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, r.width, r.height);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(img);
        return;
    }
    cairo_surface_flush(img);
    unsigned char* data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    auto byte = [](double v) { return std::uint32_t(std::lround(std::clamp(v, 0.0, 1.0) * 255)); };
    for (int j = 0; j < r.height; ++j) {
        auto* row = reinterpret_cast<std::uint32_t*>(data + std::size_t(j) * stride);
        for (int i = 0; i < r.width; ++i) {
            const double f = r.f[std::size_t(j) * r.width + i];
            if (std::isnan(f)) {
                row[i] = 0;  // transparent outside the disk
                continue;
            }
            const Rgb c = colormap(scale.position(f));
            row[i] = 0xff000000u | byte(c.r) << 16 | byte(c.g) << 8 | byte(c.b);
        }
    }
    cairo_surface_mark_dirty(img);
    cairo_save(cr);
    cairo_set_source_surface(cr, img, r.x0, r.y0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_surface_destroy(img);
}

void polyline(cairo_t* cr, const Polyline& p, const DiskLayout& d) {
    for (std::size_t k = 0; k < p.size(); ++k) {
        const PagePoint q = disk_to_page(p[k], d);
        if (k == 0) cairo_move_to(cr, q.x, q.y);
        else cairo_line_to(cr, q.x, q.y);
    }
}

void draw_panel(cairo_t* cr, const HemisphereFigure& fig, std::size_t k) {
    const HemispherePanel& p = fig.panels[k];
    const DiskLayout& d = fig.layout.disks[k];
    const double u = fig.layout.unit;
    const HemisphereView& v = fig.view;
    paint_raster(cr, p.raster, fig.scale);

    if (!v.plain) {
        if (v.cells) {
            cairo_save(cr);
            cairo_set_source_rgba(cr, 1, 1, 1, 0.55);
            cairo_set_line_width(cr, 0.6 * u);
            for (const Polyline& c : p.cells) polyline(cr, c, d);
            cairo_stroke(cr);
            cairo_restore(cr);
        }
        // Rings of equal polar angle every 15 degrees, spokes every 30.
        cairo_save(cr);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.6);
        cairo_set_line_width(cr, 0.8 * u);
        for (int t = 15; t <= 75; t += 15) {
            cairo_new_sub_path(cr);
            cairo_arc(cr, d.cx, d.cy, d.radius * theta_to_radius(t * kDeg), 0, 2 * bsdf::kPi);
        }
        for (int a = 0; a < 360; a += 30) {
            const PagePoint q = disk_to_page({std::cos(a * kDeg), std::sin(a * kDeg)}, d);
            cairo_move_to(cr, d.cx, d.cy);
            cairo_line_to(cr, q.x, q.y);
        }
        cairo_stroke(cr);
        cairo_restore(cr);
        // Ring labels beside the 90 degree spoke, where they stack without
        // touching even on the small panels of a grid.
        for (int t = 15; t <= 75; t += 15) {
            const PagePoint q = disk_to_page({0, theta_to_radius(t * kDeg)}, d);
            text(cr, format("%g", t) + "\u00b0", {q.x + 3 * u, q.y}, Font{8.5 * u, false, true}, Align::left, true);
        }
        if (p.marks.mirror) mark(cr, disk_to_page(*p.marks.mirror, d), MarkShape::circle, u);
        if (p.marks.straight) mark(cr, disk_to_page(*p.marks.straight, d), MarkShape::cross, u);
        if (p.marks.retro) mark(cr, disk_to_page(*p.marks.retro, d), MarkShape::triangle, u);
    }
    // The horizon and the azimuth labels outside it.
    cairo_save(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.0 * u);
    cairo_new_sub_path(cr);
    cairo_arc(cr, d.cx, d.cy, d.radius, 0, 2 * bsdf::kPi);
    cairo_stroke(cr);
    cairo_restore(cr);
    const double label_r = 1 + 15 * u / d.radius;
    const Font small{(v.grid() ? 8.5 : 10) * u};
    for (int a = 0; a < 360; a += 30) {
        const PagePoint q = disk_to_page({label_r * std::cos(a * kDeg), label_r * std::sin(a * kDeg)}, d);
        text(cr, format("%g", a) + "\u00b0", q, small, Align::centre, true);
    }
    if (v.grid()) text(cr, angles_label(p.angles), fig.layout.panel_titles[k], Font{10.5 * u, true}, Align::centre);
}

void draw_colour_bar(cairo_t* cr, const HemisphereFigure& fig) {
    const Rect& b = fig.layout.bar;
    const double u = fig.layout.unit;
    const ColourScale& s = fig.scale;
    cairo_save(cr);
    // The map is piecewise linear in sRGB between its anchors, as Cairo's
    // gradient interpolates: ten stops draw it exactly.
    cairo_pattern_t* g = cairo_pattern_create_linear(0, b.y + b.h, 0, b.y);
    for (int k = 0; k <= 9; ++k) {
        const Rgb c = colormap(k / 9.0);
        cairo_pattern_add_color_stop_rgb(g, k / 9.0, c.r, c.g, c.b);
    }
    cairo_set_source(cr, g);
    cairo_rectangle(cr, b.x, b.y, b.w, b.h);
    cairo_fill(cr);
    cairo_pattern_destroy(g);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.8 * u);
    cairo_rectangle(cr, b.x, b.y, b.w, b.h);
    cairo_stroke(cr);
    const Font f{10 * u};
    auto tick = [&](double t, const std::string& label) {
        const double y = b.y + b.h * (1 - t);
        cairo_move_to(cr, b.x + b.w, y);
        cairo_line_to(cr, b.x + b.w + 4 * u, y);
        cairo_stroke(cr);
        text(cr, label, {b.x + b.w + 6 * u, y}, f, Align::left, true);
    };
    tick(1, fig.bar_high);
    tick(0, fig.bar_low);
    // Intermediate ticks: decades on a log scale, quarters on a linear one, kept
    // clear of the end labels.
    if (s.hi > s.lo) {
        std::vector<double> values;
        if (s.log) {
            for (double e = std::ceil(std::log10(s.lo)); e <= std::floor(std::log10(s.hi)); ++e)
                values.push_back(std::pow(10.0, e));
        } else {
            for (int q = 1; q < 4; ++q) values.push_back(s.lo + q * (s.hi - s.lo) / 4);
        }
        const double clear = 16 * u / b.h;
        double last = -1;
        for (double val : values) {
            const double t = s.position(val);
            if (t < clear || t > 1 - clear || t - last < clear) continue;
            tick(t, format_value(val));
            last = t;
        }
    }
    text(cr, std::string("f (1/sr), ") + (s.log ? "log" : "linear"), {b.x - 2 * u, b.y - 24 * u}, Font{10 * u, true});
    if (fig.bottom_is_min_positive)
        text(cr, "bottom: smallest f > 0", {b.x - 2 * u, b.y - 10 * u}, Font{9 * u});
    cairo_restore(cr);
}

std::string bar_description(const HemisphereFigure& fig) {
    std::string d = "colour bar: bottom " + fig.bar_low + " top " + fig.bar_high + " (f in 1/sr, " +
                    (fig.scale.log ? "log" : "linear") + " scale; bottom = ";
    d += fig.bottom_is_min_positive ? "smallest positive f" : "minimum of f";
    d += fig.view.grid() ? " over the drawn slices, top = their maximum)" : " over the drawn slice, top = its maximum)";
    return d;
}

// ------------------------------------------------------------------ directional

// Okabe and Ito's colour-blind-safe palette (2008): blue, orange, bluish green,
// vermillion, one per principal azimuth, with a dash pattern each.
constexpr Rgb kAzimuthColours[4] = {
    {0 / 255.0, 114 / 255.0, 178 / 255.0},
    {230 / 255.0, 159 / 255.0, 0 / 255.0},
    {0 / 255.0, 158 / 255.0, 115 / 255.0},
    {213 / 255.0, 94 / 255.0, 0 / 255.0},
};

void set_dash(cairo_t* cr, int k, double u) {
    const double dash[2] = {6 * u, 3 * u}, dot[2] = {1.5 * u, 2.5 * u}, dashdot[4] = {6 * u, 2.5 * u, 1.5 * u, 2.5 * u};
    switch (k) {
        case 0: cairo_set_dash(cr, nullptr, 0, 0); break;
        case 1: cairo_set_dash(cr, dash, 2, 0); break;
        case 2: cairo_set_dash(cr, dot, 2, 0); break;
        default: cairo_set_dash(cr, dashdot, 4, 0); break;
    }
}

// The smallest of 1, 2, 2.5, 5 times a power of ten that is >= v.
double nice_ceiling(double v) {
    if (!(v > 0)) return 1;
    const double p = std::pow(10.0, std::floor(std::log10(v)));
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
        if (m * p >= v * (1 - 1e-12)) return m * p;
    return 10 * p;
}

}  // namespace

std::string format_value(double v) { return format("%.4g", v); }

HemisphereFigure hemisphere_figure(const bsdf::Bsdf& b, const HemisphereView& view) {
    HemisphereFigure fig;
    fig.view = view;
    if (fig.view.incident.empty()) fig.view.incident.push_back(Angles{});
    fig.layout = hemisphere_layout(view.width, int(fig.view.incident.size()));
    double lo = INFINITY, hi = -INFINITY, lo_pos = INFINITY;
    for (std::size_t k = 0; k < fig.view.incident.size(); ++k) {
        HemispherePanel p;
        p.angles = fig.view.incident[k];
        p.in = incident_vector(view.block, p.angles);
        p.raster = sample_slice(b, view.block, p.in, fig.layout.disks[k]);
        p.marks = marks_of(view.block, p.in);
        if (view.cells) p.cells = cell_outlines(b, view.block, p.in);
        lo = std::min(lo, p.raster.min);
        hi = std::max(hi, p.raster.max);
        if (p.raster.min_positive > 0) lo_pos = std::min(lo_pos, p.raster.min_positive);
        fig.panels.push_back(std::move(p));
    }
    fig.min = lo;
    fig.max = hi;
    fig.min_positive = std::isfinite(lo_pos) ? lo_pos : 0.0;
    fig.scale = make_scale(fig.min, fig.min_positive, fig.max, view.log);
    fig.bottom_is_min_positive = bottom_is_positive_min(fig.min, fig.min_positive, view.log);
    fig.bar_low = format_value(fig.bottom_is_min_positive ? fig.min_positive : fig.min);
    fig.bar_high = format_value(fig.max);
    fig.text.title = view.file_label + ": " + std::string(block_name(view.block)) + ", " + view.band_label;
    if (!fig.view.grid()) fig.text.title += ", in " + angles_label(fig.view.incident[0]);
    fig.text.description = bar_description(fig);
    return fig;
}

// A white page headed by the file name in bold and one line under it.
void draw_header(cairo_t* cr, PagePoint at, double u, const std::string& file, const std::string& subtitle) {
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, file, at, Font{14 * u, true});
    text(cr, subtitle, {at.x, at.y + 19 * u}, Font{11 * u});
}

void draw_hemisphere_figure(cairo_t* cr, const HemisphereFigure& fig) {
    const double u = fig.layout.unit;
    const HemisphereView& v = fig.view;
    std::string line2 = block_label(v.block) + "  \u00b7  " + v.band_label;
    if (!v.grid()) line2 += "  \u00b7  in " + angles_label(fig.panels[0].angles);
    draw_header(cr, fig.layout.title, u, v.file_label, line2);
    for (std::size_t k = 0; k < fig.panels.size(); ++k) draw_panel(cr, fig, k);
    draw_colour_bar(cr, fig);

    // Legend of the marks, and the projection.
    PagePoint at = fig.layout.legend;
    const Font f{10 * u};
    if (!v.plain) {
        struct Entry {
            MarkShape shape;
            const char* label;
        };
        std::vector<Entry> entries;
        if (bsdf::is_transmission(v.block)) {
            entries.push_back({MarkShape::cross, "straight through"});
        } else {
            entries.push_back({MarkShape::circle, "mirror"});
            entries.push_back({MarkShape::triangle, "retro (toward the light)"});
        }
        for (const Entry& e : entries) {
            mark(cr, {at.x + 6 * u, at.y}, e.shape, u);
            cairo_set_source_rgb(cr, 0, 0, 0);
            text(cr, e.label, {at.x + 16 * u, at.y}, f, Align::left, true);
            cairo_text_extents_t te;
            cairo_text_extents(cr, e.label, &te);
            at.x += 16 * u + te.x_advance + 14 * u;
        }
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, "Lambert equal-area, seen from +Z", {fig.layout.width - 12 * u, fig.layout.legend.y}, Font{9 * u},
         Align::right, true);
}

DirectionalFigure directional_figure(const bsdf::Bsdf& b, const DirectionalView& view) {
    DirectionalFigure fig;
    fig.view = view;
    fig.layout = directional_layout(view.width);
    fig.curves = directional_curves(b);
    double top = 0;
    for (const DirectionalCurve& c : fig.curves)
        for (double v : c.value)
            if (std::isfinite(v)) top = std::max(top, v);
    fig.y_max = nice_ceiling(top);
    fig.text.title = view.file_label + ": directional-hemispherical T and R, " + view.band_label;
    fig.text.description = "T and R against the incident polar angle for light arriving on +Z (front) and -Z "
                           "(back), azimuths 0, 90, 180, 270 degrees; value axis 0 to " + format("%g", fig.y_max);
    return fig;
}

void draw_directional_figure(cairo_t* cr, const DirectionalFigure& fig) {
    const double u = fig.layout.unit;
    draw_header(cr, fig.layout.title, u, fig.view.file_label,
                "directional-hemispherical transmittance T and reflectance R  \u00b7  " + fig.view.band_label);
    const char* titles[4] = {"T, light arriving on +Z (front)", "R, light arriving on +Z (front)",
                             "T, light arriving on \u2212Z (back)", "R, light arriving on \u2212Z (back)"};
    const Font tick_font{9.5 * u};
    const double y_step = fig.y_max / 5;
    for (int k = 0; k < 4; ++k) {
        const Rect& r = fig.layout.plots[k];
        const int side = k < 2 ? 1 : -1;
        const bool transmission = k % 2 == 0;
        auto px = [&](double theta) { return r.x + r.w * theta / 90; };
        auto py = [&](double v) { return r.y + r.h * (1 - v / fig.y_max); };
        cairo_save(cr);
        // Grid lines and ticks.
        cairo_set_line_width(cr, 0.5 * u);
        cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
        for (int t = 15; t < 90; t += 15) {
            cairo_move_to(cr, px(t), r.y);
            cairo_line_to(cr, px(t), r.y + r.h);
        }
        for (int q = 1; q < 5; ++q) {
            cairo_move_to(cr, r.x, py(q * y_step));
            cairo_line_to(cr, r.x + r.w, py(q * y_step));
        }
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 0.8 * u);
        cairo_rectangle(cr, r.x, r.y, r.w, r.h);
        cairo_stroke(cr);
        for (int t = 0; t <= 90; t += 15) {
            cairo_move_to(cr, px(t), r.y + r.h);
            cairo_line_to(cr, px(t), r.y + r.h + 4 * u);
            cairo_stroke(cr);
            text(cr, format("%g", t), {px(t), r.y + r.h + 15 * u}, tick_font, Align::centre);
        }
        for (int q = 0; q <= 5; ++q) {
            cairo_move_to(cr, r.x - 4 * u, py(q * y_step));
            cairo_line_to(cr, r.x, py(q * y_step));
            cairo_stroke(cr);
            text(cr, format("%g", q * y_step), {r.x - 6 * u, py(q * y_step)}, tick_font, Align::right, true);
        }
        text(cr, "incident \u03b8 (degrees)", {r.x + r.w / 2, r.y + r.h + 30 * u}, Font{10 * u}, Align::centre);
        text(cr, titles[k], {r.x, r.y - 8 * u}, Font{10.5 * u, true});
        // The value axis's name, turned to read upward.
        cairo_save(cr);
        cairo_translate(cr, r.x - 44 * u, r.y + r.h / 2);
        cairo_rotate(cr, -bsdf::kPi / 2);
        text(cr, transmission ? "T" : "R", {0, 0}, Font{11 * u, true}, Align::centre);
        cairo_restore(cr);
        // The curves, clipped to the plot.
        cairo_rectangle(cr, r.x, r.y, r.w, r.h);
        cairo_clip(cr);
        cairo_set_line_width(cr, 1.6 * u);
        cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
        int a = 0;
        for (const DirectionalCurve& c : fig.curves) {
            if (c.side != side || c.transmission != transmission) continue;
            for (std::size_t i = 0; i < c.theta.size(); ++i) {
                if (i == 0) cairo_move_to(cr, px(c.theta[i]), py(c.value[i]));
                else cairo_line_to(cr, px(c.theta[i]), py(c.value[i]));
            }
            set_rgb(cr, kAzimuthColours[a % 4]);
            set_dash(cr, a % 4, u);
            cairo_stroke(cr);
            ++a;
        }
        cairo_restore(cr);
    }
    // Legend: one entry per azimuth of the incident vector.
    PagePoint at = fig.layout.legend;
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, "incident azimuth \u03c6:", at, Font{10 * u}, Align::left, true);
    at.x += 120 * u;
    for (int k = 0; k < 4; ++k) {
        cairo_save(cr);
        set_rgb(cr, kAzimuthColours[k]);
        set_dash(cr, k, u);
        cairo_set_line_width(cr, 1.6 * u);
        cairo_move_to(cr, at.x, at.y);
        cairo_line_to(cr, at.x + 28 * u, at.y);
        cairo_stroke(cr);
        cairo_restore(cr);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text(cr, format("%g", kPrincipalAzimuths[k]) + "\u00b0", {at.x + 33 * u, at.y}, Font{10 * u}, Align::left,
             true);
        at.x += 85 * u;
    }
}

}  // namespace bsdfplot
