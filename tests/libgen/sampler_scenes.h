// Small analytic scenes for the photon sampler tests, built in code (no readers).
#pragma once

#include <array>
#include <cmath>

#include <libgen/generate/generator.h>
#include <libgen/scene/scene.h>

namespace testscenes {

using namespace bsdf;

// A quadrilateral p0..p3, counter-clockwise seen from its front.
inline void add_quad(Scene& s, Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3, std::uint32_t front, std::uint32_t back) {
    const std::array<std::uint32_t, 4> loop{s.add_vertex(p0), s.add_vertex(p1), s.add_vertex(p2), s.add_vertex(p3)};
    s.add_face(loop, front, back, 0);
}

// An axis-aligned rectangle [x0,x1]x[y0,y1] at depth z, front toward +Z.
inline void add_plate(Scene& s, double x0, double x1, double y0, double y1, double z, std::uint32_t front,
                      std::uint32_t back) {
    add_quad(s, {x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}, front, back);
}

inline Bounds box(double x0, double x1, double y0, double y1, double z0, double z1) {
    Bounds b;
    b.lo = {x0, y0, z0};
    b.hi = {x1, y1, z1};
    return b;
}

inline GenerateConfig klems_config(Bounds b, std::uint64_t samples) {
    GenerateConfig c;
    c.basis = BasisKind::klems;
    c.box = b;
    c.samples = samples;
    c.seed = 1;
    return c;
}

}  // namespace testscenes
