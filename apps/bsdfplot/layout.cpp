#include "layout.h"

#include <cmath>

namespace bsdfplot {

HemisphereLayout hemisphere_layout(int width, int panels) {
    const bool single = panels <= 1;
    const int n = single ? 1 : panels;
    const int columns = single ? 1 : int(std::ceil(std::sqrt(double(n)) - 1e-9));
    const int rows = (n + columns - 1) / columns;
    const double R = single ? 200 : 115, M = single ? 40 : 36, T = single ? 0 : 18;
    const double left = 20, top = 60, right = 140, bottom = 40;
    const double panel_w = 2 * (R + M), panel_h = T + 2 * (R + M);
    const double design_w = left + columns * panel_w + right;
    const double design_h = top + rows * panel_h + bottom;

    HemisphereLayout l;
    l.unit = width / design_w;
    const double u = l.unit;
    l.width = width;
    l.height = int(std::ceil(design_h * u));
    for (int k = 0; k < n; ++k) {
        const int row = k / columns, col = k % columns;
        const double x0 = left + col * panel_w, y0 = top + row * panel_h;
        DiskLayout d;
        d.cx = std::round((x0 + M + R) * u);
        d.cy = std::round((y0 + T + M + R) * u);
        d.radius = std::round(R * u);
        l.disks.push_back(d);
        l.panel_titles.push_back({(x0 + M + R) * u, (y0 + T - 2) * u});
    }
    const double bar_x = left + columns * panel_w + 10;
    l.bar = {bar_x * u, (top + T + M) * u, 18 * u, 2 * R * u};
    l.title = {left * u, 24 * u};
    l.legend = {left * u, (design_h - 14) * u};
    return l;
}

DirectionalLayout directional_layout(int width) {
    // Two columns (T, R) by two rows (front, back): plot areas 270 x 210 with
    // 70 units on the left for the tick labels, 60 below for the axis title.
    const double design_w = 680, design_h = 640;
    DirectionalLayout l;
    l.unit = width / design_w;
    const double u = l.unit;
    l.width = width;
    l.height = int(std::ceil(design_h * u));
    for (int row = 0; row < 2; ++row)
        for (int col = 0; col < 2; ++col)
            l.plots.push_back({(70 + col * 330) * u, (80 + row * 270) * u, 270 * u, 210 * u});
    l.title = {20 * u, 24 * u};
    l.legend = {70 * u, (design_h - 16) * u};
    return l;
}

}  // namespace bsdfplot
