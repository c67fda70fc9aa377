#include "slice.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>

namespace bsdfplot {

using bsdf::BlockDirection;
using bsdf::Point2;
using bsdf::Vec3;

namespace {

constexpr double kDeg = bsdf::kPi / 180.0;

// The outline of the square box [a0, a1] x [b0, b1], mapped through `to_disk`,
// with enough points per edge that the curved image looks smooth.
template <class ToDisk>
Polyline box_outline(double a0, double a1, double b0, double b1, ToDisk to_disk) {
    const int steps = std::clamp(int(std::ceil((a1 - a0) * 64)), 2, 64);
    Polyline p;
    auto edge = [&](double xa, double ya, double xb, double yb) {
        for (int k = 0; k < steps; ++k) {
            const double w = double(k) / steps;
            p.push_back(to_disk(Point2{xa + w * (xb - xa), ya + w * (yb - ya)}));
        }
    };
    edge(a0, b0, a1, b0);
    edge(a1, b0, a1, b1);
    edge(a1, b1, a0, b1);
    edge(a0, b1, a0, b0);
    p.push_back(p.front());
    return p;
}

}  // namespace

std::optional<BlockDirection> parse_block(std::string_view n) {
    if (n == "tf") return BlockDirection::TransmissionBack;
    if (n == "tb") return BlockDirection::TransmissionFront;
    if (n == "rf") return BlockDirection::ReflectionBack;
    if (n == "rb") return BlockDirection::ReflectionFront;
    return std::nullopt;
}

std::string_view block_name(BlockDirection d) {
    switch (d) {
        case BlockDirection::TransmissionBack: return "tf";
        case BlockDirection::TransmissionFront: return "tb";
        case BlockDirection::ReflectionBack: return "rf";
        case BlockDirection::ReflectionFront: return "rb";
    }
    return "?";
}

Vec3 incident_vector(BlockDirection block, Angles a) {
    return bsdf::direction_from_angles(a.theta * kDeg, a.phi * kDeg, bsdf::incident_side(block));
}

SliceRaster sample_slice(const bsdf::Bsdf& b, BlockDirection block, Vec3 in, const DiskLayout& disk) {
    SliceRaster r;
    r.x0 = int(std::floor(disk.cx - disk.radius));
    r.y0 = int(std::floor(disk.cy - disk.radius));
    r.width = int(std::ceil(disk.cx + disk.radius)) - r.x0;
    r.height = int(std::ceil(disk.cy + disk.radius)) - r.y0;
    r.f.assign(std::size_t(r.width) * r.height, std::numeric_limits<double>::quiet_NaN());
    const int side = bsdf::exiting_side(block);
    double lo = INFINITY, hi = -INFINITY, lo_pos = INFINITY;
    for (int j = 0; j < r.height; ++j)
        for (int i = 0; i < r.width; ++i) {
            const Point2 p = page_to_disk({r.x0 + i + 0.5, r.y0 + j + 0.5}, disk);
            if (!(p.x * p.x + p.y * p.y < 1.0)) continue;
            const double f = b.eval(in, disk_to_direction(p, side));
            r.f[std::size_t(j) * r.width + i] = f;
            lo = std::min(lo, f);
            hi = std::max(hi, f);
            if (f > 0) lo_pos = std::min(lo_pos, f);
        }
    if (hi >= lo) {
        r.min = lo;
        r.max = hi;
    }
    r.min_positive = std::isfinite(lo_pos) ? lo_pos : 0.0;
    return r;
}

Marks marks_of(BlockDirection block, Vec3 in) {
    Marks m;
    if (bsdf::is_transmission(block)) {
        m.straight = direction_to_disk(-in);
    } else {
        m.mirror = direction_to_disk({-in.x, -in.y, in.z});
        m.retro = direction_to_disk(in);
    }
    return m;
}

std::vector<Polyline> cell_outlines(const bsdf::Bsdf& b, BlockDirection block, Vec3 in) {
    std::vector<Polyline> out;
    const bsdf::DataBlock* data = b.data_block(block);
    if (!data) return out;
    const int side = bsdf::exiting_side(block);
    if (data->is_matrix()) {
        // Front-exiting patches; a back-exiting index is that of (x, y, -z)
        // (klems.md §3), so the patches have the same (x, y) on both sides.
        const bsdf::KlemsBasis& basis = data->matrix().exiting;
        for (const bsdf::KlemsBand& band : basis.bands()) {
            const double r0 = theta_to_radius(band.theta_lo * kDeg), r1 = theta_to_radius(band.theta_hi * kDeg);
            if (band.theta_hi < 90) {
                Polyline ring;
                for (int k = 0; k <= 180; ++k) {
                    const double phi = 2 * bsdf::kPi * k / 180;
                    ring.push_back({r1 * std::cos(phi), r1 * std::sin(phi)});
                }
                out.push_back(std::move(ring));
            }
            if (band.nphi < 2) continue;
            for (int k = 0; k < band.nphi; ++k) {
                const double phi = 2 * bsdf::kPi * (k - 0.5) / band.nphi;  // patch k is centred on 360 k / n
                out.push_back({{r0 * std::cos(phi), r0 * std::sin(phi)}, {r1 * std::cos(phi), r1 * std::sin(phi)}});
            }
        }
        return out;
    }
    const bsdf::TensorTree& tree = data->tree();
    if (tree.rank() == 4) {
        const Point2 c = bsdf::rank4_incident_coords(in);
        auto to_disk = [&](Point2 s) { return direction_to_disk(bsdf::exiting_from_square(s, side)); };
        tree.for_each_cell_at(0b0011, {c.x, c.y, 0, 0}, [&](const bsdf::TreeCell& cell) {
            out.push_back(box_outline(cell.lo[2], cell.lo[2] + cell.edge, cell.lo[3], cell.lo[3] + cell.edge, to_disk));
        });
    } else {
        // Rank 3 stores o rotated by `ang` about +Z (tensor-tree.md §3.2, as
        // rank3_coords computes it); the cells are turned back by -ang.
        const double a = std::atan2(-in.y, -in.x);
        const double c = std::cos(a), s = std::sin(a);
        auto to_disk = [&](Point2 q) {
            const Vec3 r = bsdf::exiting_from_square(q, side);
            return direction_to_disk({r.x * c - r.y * s, r.x * s + r.y * c, r.z});
        };
        tree.for_each_cell_at(0b001, {bsdf::rank3_incident_coord(in), 0, 0, 0}, [&](const bsdf::TreeCell& cell) {
            out.push_back(box_outline(cell.lo[1], cell.lo[1] + cell.edge, cell.lo[2], cell.lo[2] + cell.edge, to_disk));
        });
    }
    return out;
}

}  // namespace bsdfplot
