// A tensor tree as a component of the BSDF library (tensor-tree.md §7-12):
// lookup, Lambertian extraction, integrals, and the per-slice Hilbert sampling
// tables, cached. Not installed; only src/bsdf/ includes it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <unordered_map>
#include <vector>

#include <libreduce/basis/hilbert.h>
#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/radiance_perturbation.h>

#include "bsdf_support.h"
#include "sampling_table.h"

namespace bsdf::bsdf_internal {

// The distribution of one incident slice (tensor-tree.md §9.3).
struct TreeCdf {
    double total = 0;                    // cTotal: directional-hemispherical value
    std::vector<std::uint64_t> hndx;     // K + 1 entries, 32-bit Hilbert indices (16 bits per axis)
    std::vector<std::uint32_t> cuml;     // K + 1 entries
    double s_min = 1, w_max = 0;         // cell edges (units of 1)
};

class TreeComponent final : public BsdfComponent {
public:
    TreeComponent(BlockDirection d, TensorTree t) : BsdfComponent(d), t_(std::move(t)) {}

    bool live(const TreeCell& c) const { return t_.rank() != 3 || c.lo[0] + 0.5 * c.edge < 0.5; }

    // Grey extraction (tensor-tree.md §7.3); returns the Lambertian value.
    double extract_lambertian() {
        double vmin = std::numeric_limits<double>::max();
        t_.for_each_cell([&](const TreeCell& c) {
            if (live(c)) vmin = std::min(vmin, double(c.value));
        });
        if (!(vmin > kTreeMinDiffuse && vmin < kTreeMaxDiffuse)) return 0.0;
        return subtract(vmin);
    }

    // Takes ymin from every leaf (clamped at 0); returns the Lambertian value.
    double subtract(double ymin) {
        for (float& v : t_.values()) v = std::max(0.0f, float(v - ymin));
        return kPi * ymin;
    }

    // Coloured extraction (tensor-tree.md §7.3 steps 1, 2, 4): per-channel minima
    // of the sharp-RGB shares of every live leaf, its Y with the u', v' box
    // averages over the leaf; the sum is taken from Y, no upper cut-off. (The
    // u'/v' trees are kept as stored: eval_xyz uses the data as a whole.)
    double extract_lambertian(const TensorTree& u, const TensorTree& v) {
        std::array<double, 3> m{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::max()};
        bool any = false;
        const int R = t_.rank();
        t_.for_each_cell([&](const TreeCell& c) {
            if (!live(c)) return;
            TreePoint hi = c.lo;
            for (int d = 0; d < R; ++d) hi[d] += c.edge;
            const Xyz e = xyz_from_uv(u.box_average(c.lo, hi), v.box_average(c.lo, hi), c.value);
            const auto s = sharp_shares(e.X, e.Y, e.Z);
            for (int ch = 0; ch < 3; ++ch) m[ch] = std::min(m[ch], s[ch]);
            any = true;
        });
        const double ymin = any ? m[0] + m[1] + m[2] : 0.0;
        if (!(ymin > kTreeMinDiffuse)) return 0.0;
        return subtract(ymin);
    }

    void finish() {
        w_min_ = t_.min_cell_edge();
        quantum_ = std::min(1.0 / 256, w_min_);
        // Maximum directional-hemispherical value (§8): boxes of the incident
        // coordinates of edge max(w_min, 1/32), averaged over the exiting square.
        const double step = std::max(w_min_, 1.0 / 32);
        const int n = int(std::lround(1.0 / step));
        max_hemi_ = 0;
        if (t_.rank() == 3) {
            for (int k = 0; k * step < 0.5 - 1e-6; ++k)
                max_hemi_ = std::max(max_hemi_, kPi * t_.box_average({k * step, 0, 0, 0}, {(k + 1) * step, 1, 1, 1}));
        } else {
            for (int k = 0; k < n; ++k)
                for (int l = 0; l < n; ++l)
                    max_hemi_ = std::max(max_hemi_, kPi * t_.box_average({k * step, l * step, 0, 0},
                                                                          {(k + 1) * step, (l + 1) * step, 1, 1}));
        }
    }

    bool oriented(Vec3& in, Vec3& out) const {
        if (on_side(in, in_side()) && on_side(out, out_side())) return true;
        if (is_transmission(direction_) && on_side(out, in_side()) && on_side(in, out_side())) {
            std::swap(in, out);
            return true;
        }
        return false;
    }

    double eval(Vec3 in, Vec3 out) const override {
        if (!oriented(in, out)) return 0.0;
        return t_.lookup(tree_coords(t_.rank(), in, out));
    }

    double eval_radiance(Vec3 in, Vec3 out) const override {
        if (!oriented(in, out)) return 0.0;
        const TreePoint p = tree_coords(t_.rank(), in, out);
        TreeCell c = t_.lookup_cell(p);
        // libBSDF's corner is floor(n p) cells, unclamped: a coordinate below 0
        // (rank 3 beyond 89.9 degrees of incidence) has its corner below the box.
        for (int d = 0; d < t_.rank(); ++d)
            if (p[d] < 0) c.lo[d] = std::floor(p[d] / c.edge) * c.edge;
        return radiance_perturb(c.value, radiance_tree_factor(t_.rank(), c.lo));
    }

    std::shared_ptr<const TreeCdf> cdf(Vec3 in, bool& reversed) const {
        reversed = false;
        if (!on_side(in, in_side())) {
            if (!is_transmission(direction_) || t_.rank() == 3) return nullptr;  // §9.2
            reversed = true;
        }
        TreePoint fixed{};
        unsigned mask;
        if (t_.rank() == 3) {
            fixed[0] = rank3_incident_coord(in);
            mask = 1;
        } else if (!reversed) {
            const Point2 c = rank4_incident_coords(in);
            fixed[0] = c.x;
            fixed[1] = c.y;
            mask = 3;
        } else {
            const Point2 c = disk_to_square({in.x, in.y});
            fixed[2] = c.x;
            fixed[3] = c.y;
            mask = 12;
        }
        // Quantised fixed coordinates: every leaf is at least a quantum wide and
        // dyadically aligned, so the slice through the quantum's centre holds the
        // same cells as the exact one; the quantum index is the cache key.
        std::uint64_t key = reversed ? 1 : 0;
        const double q = quantum_;
        const std::uint64_t nq = std::uint64_t(std::lround(1.0 / q));
        for (int d = 0; d < 4; ++d) {
            if (!(mask >> d & 1)) continue;
            std::int64_t idx = std::int64_t(std::floor(fixed[d] / q));
            idx = std::clamp<std::int64_t>(idx, 0, std::int64_t(nq) - 1);
            fixed[d] = (double(idx) + 0.5) * q;
            key = key * (nq + 1) + std::uint64_t(idx) + 1;
        }
        {
            // Readers share the lock: threads sampling a loaded tree (a BSDF
            // material in genbsdf's scene) do not wait for each other.
            std::shared_lock<std::shared_mutex> lock(mutex_);
            auto it = cache_.find(key);
            if (it != cache_.end()) return it->second;
        }
        auto made = std::make_shared<TreeCdf>(build(mask, fixed, reversed));
        std::unique_lock<std::shared_mutex> lock(mutex_);
        if (cache_.size() >= kCacheEntries) cache_.clear();
        cache_.emplace(key, made);
        return made;
    }

    TreeCdf build(unsigned mask, const TreePoint& fixed, bool reversed) const {
        struct Rec {
            std::uint64_t h;
            double w2v;
        };
        std::vector<Rec> recs;
        TreeCdf c;
        const int R = t_.rank();
        double wmin = 65536.0, wmax = 0;
        t_.for_each_cell_at(mask, fixed, [&](const TreeCell& cell) {
            double u, v;
            if (!reversed) {
                u = cell.lo[R - 2];
                v = cell.lo[R - 1];
            } else {
                u = 1.0 - cell.lo[0] - cell.edge;
                v = 1.0 - cell.lo[1] - cell.edge;
            }
            const double wd = std::max(1.0, std::floor(cell.edge * 65536.0 + 0.5));
            const std::uint64_t w = std::uint64_t(wd);
            const std::uint32_t U = std::uint32_t(std::min(65535.0, std::floor(u * 65536.0 + 0.5)));
            const std::uint32_t V = std::uint32_t(std::min(65535.0, std::floor(v * 65536.0 + 0.5)));
            const std::uint64_t h = hilbert_index(U, V, 16) & ~(w * w - 1);
            recs.push_back({h, double(cell.value) * wd * wd});
            wmin = std::min(wmin, wd);
            wmax = std::max(wmax, wd);
        });
        std::sort(recs.begin(), recs.end(), [](const Rec& a, const Rec& b) { return a.h < b.h; });
        double T = 1e-20;
        std::vector<double> w(recs.size());
        for (std::size_t k = 0; k < recs.size(); ++k) T += (w[k] = recs[k].w2v);
        c.total = T * kPi / (65536.0 * 65536.0);
        c.cuml = cumulate(w, T);
        c.hndx.resize(recs.size() + 1);
        for (std::size_t k = 0; k < recs.size(); ++k) c.hndx[k] = recs[k].h;
        c.hndx[recs.size()] = std::uint64_t(1) << 32;  // the end of the curve: cells tile it exactly
        c.s_min = wmin / 65536.0;
        c.w_max = wmax / 65536.0;
        if (c.total < 1e-12) c.total = 0;
        return c;
    }

    double direct_hemi(Vec3 in) const override {
        bool rev;
        auto c = cdf(in, rev);
        return c ? c->total : 0.0;
    }

    // tensor-tree.md §9.4, with the two rand01() jitters taken from u.
    Vec3 sample(Vec3 in, double r, Point2 u) const override {
        bool rev;
        auto c = cdf(in, rev);
        if (!c || c->total <= 0) return {};
        double f;
        const std::size_t k = draw(c->cuml, r, f);
        const double hd = (f * double(c->hndx[k + 1]) + (1 - f) * double(c->hndx[k])) * 4294967296.0;
        const std::uint64_t H = hd >= 18446744073709551615.0 ? ~std::uint64_t(0) : std::uint64_t(hd);
        std::uint32_t X, Y;
        hilbert_point(H, 32, X, Y);
        const double sx = (X + std::clamp(u.x, 0.0, 1.0)) / 4294967296.0;
        const double sy = (Y + std::clamp(u.y, 0.0, 1.0)) / 4294967296.0;
        Vec3 v = exiting_from_square({sx, sy}, rev ? in_side() : out_side());
        if (t_.rank() == 3) {
            const double a = std::atan2(-in.y, -in.x), ca = std::cos(a), sa = std::sin(a);
            v = {v.x * ca - v.y * sa, v.x * sa + v.y * ca, v.z};
        }
        return v;
    }

    double resolution(Vec3 in, Vec3 out) const override {
        if (!oriented(in, out)) return kPi;
        const double e = t_.cell_edge(tree_coords(t_.rank(), in, out));
        return kPi * e * e;
    }

    Resolution resolution(Vec3 in) const override {
        bool rev;
        auto c = cdf(in, rev);
        if (!c || c->hndx.size() < 2) return {kPi, kPi};
        return {kPi * c->s_min * c->s_min, kPi * c->w_max * c->w_max};
    }

    double hemi_hemi() const override {
        if (t_.rank() == 4) return kPi * t_.box_average({0, 0, 0, 0}, {1, 1, 1, 1});
        // Rank 3: the incident measure is d(sin^2 theta) = 4(1 - 2 p0) dp0 over
        // the live half p0 in [0, 0.5) (MANIFEST convention 5).
        double s = 0;
        t_.for_each_cell([&](const TreeCell& c) {
            const double a = std::max(0.0, c.lo[0]), b = std::min(0.5, c.lo[0] + c.edge);
            if (b <= a) return;
            const double w = 4 * ((b - b * b) - (a - a * a));
            s += c.value * w * c.edge * c.edge;
        });
        return kPi * s;
    }

    double min_resolution() const override { return kPi * w_min_ * w_min_; }
    bool is_tree() const override { return true; }
    const TensorTree& tree() const { return t_; }

private:
    static constexpr std::size_t kCacheEntries = 1 << 14;
    TensorTree t_;
    double w_min_ = 1, quantum_ = 1.0 / 256;
    mutable std::shared_mutex mutex_;
    mutable std::unordered_map<std::uint64_t, std::shared_ptr<const TreeCdf>> cache_;
};

}  // namespace bsdf::bsdf_internal
