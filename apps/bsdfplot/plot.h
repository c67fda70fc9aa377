// bsdfplot's two figures: the hemisphere view (f over the exiting hemisphere of
// one block, one panel per incident direction) and the directional-hemispherical
// figure (T and R against the incident polar angle). Each is built from the BSDF
// into a value (data, layout and the words on the page) and then drawn on a
// Cairo context; layout.h says where things go.
#pragma once

#include <string>
#include <vector>

#include <cairo.h>

#include <libreduce/bsdf/bsdf.h>

#include "canvas.h"
#include "colormap.h"
#include "directional.h"
#include "layout.h"
#include "slice.h"

namespace bsdfplot {

struct HemisphereView {
    std::string file_label;   // the file as named in the title
    std::string band_label;   // "Visible", "Solar", ...
    bsdf::BlockDirection block = bsdf::BlockDirection::TransmissionBack;
    std::vector<Angles> incident;  // one panel each (none: normal incidence)
    bool log = true;
    bool cells = false;       // outline the data's cells in each slice
    bool plain = false;       // nothing drawn inside the disk but the values
    int width = 640;
    // Small multiples (one panel per direction, shared scale), as the layout
    // (hemisphere_layout) draws more than one panel.
    bool grid() const { return incident.size() > 1; }
};

struct HemispherePanel {
    Angles angles;
    bsdf::Vec3 in;
    SliceRaster raster;
    Marks marks;
    std::vector<Polyline> cells;
};

struct HemisphereFigure {
    HemisphereView view;
    HemisphereLayout layout;
    std::vector<HemispherePanel> panels;
    // Extremes of f over every panel's sampled pixels; the colour scale is shared.
    double min = 0, max = 0, min_positive = 0;
    ColourScale scale;
    bool bottom_is_min_positive = false;
    std::string bar_low, bar_high;  // the bar's end labels as drawn
    PageText text;
};

HemisphereFigure hemisphere_figure(const bsdf::Bsdf& bsdf, const HemisphereView& view);
void draw_hemisphere_figure(cairo_t* cr, const HemisphereFigure& figure);

struct DirectionalView {
    std::string file_label, band_label;
    int width = 640;
};

struct DirectionalFigure {
    DirectionalView view;
    DirectionalLayout layout;
    std::vector<DirectionalCurve> curves;
    double y_max = 1;  // shared value axis 0..y_max
    PageText text;
};

DirectionalFigure directional_figure(const bsdf::Bsdf& bsdf, const DirectionalView& view);
void draw_directional_figure(cairo_t* cr, const DirectionalFigure& figure);

// A value as the colour bar labels it (4 significant digits).
std::string format_value(double v);

}  // namespace bsdfplot
