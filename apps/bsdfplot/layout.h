// Where things go on bsdfplot's pages, in pixels (PNG) or points (SVG, PDF).
// Every figure is designed on a fixed grid of design units and scaled to the
// requested width; disk centres and radii are rounded to whole pixels so that
// the value raster is aligned with the PNG's pixels (bsdfplot --describe prints
// them).
//
// Hemisphere view, one panel per incident direction (design units):
//   page   width 20 + 2(R + M) * columns + 140, height 60 + rows * (T + 2(R + M)) + 40
//   panel  disk radius R, margin M for the azimuth labels, title strip T above
//          (T = 0 for a single panel, whose direction is in the page title)
//   single panel: R = 200, M = 40, so at the default width 640 the disk's centre
//          is (260, 300) and its radius 200 pixels, the page 640 x 580;
//   grid:  R = 115, M = 36, T = 18; columns = ceil(sqrt(n)), rows = ceil(n / columns).
//   colour bar: 18 wide, 10 right of the panels, as tall as one disk (first row).
// Directional-hemispherical figure: 2 x 2 plot areas of 270 x 210 at x = 70, 400
//   and y = 80, 350, page 680 x 640 design units.
#pragma once

#include <vector>

#include "projection.h"

namespace bsdfplot {

struct Rect {
    double x = 0, y = 0, w = 0, h = 0;
};

struct HemisphereLayout {
    int width = 0, height = 0;  // page size, whole pixels
    double unit = 1;            // pixels per design unit
    std::vector<DiskLayout> disks;
    std::vector<PagePoint> panel_titles;  // centre of each panel's title (grids)
    Rect bar;                   // the colour bar's box
    PagePoint title;            // left end of the page title's first line
    PagePoint legend;           // left end of the legend line
};

// The layout of a hemisphere view of `panels` panels on a page `width` wide.
HemisphereLayout hemisphere_layout(int width, int panels);

struct DirectionalLayout {
    int width = 0, height = 0;
    double unit = 1;
    std::vector<Rect> plots;  // plot areas: front T, front R, back T, back R
    PagePoint title;
    PagePoint legend;
};

DirectionalLayout directional_layout(int width);

}  // namespace bsdfplot
