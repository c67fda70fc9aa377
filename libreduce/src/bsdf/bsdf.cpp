#include <libreduce/bsdf/bsdf.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/global_control.h>

#include <libreduce/basis/hilbert.h>
#include <libreduce/bsdf/radiance_perturbation.h>
#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/xml/xml_reader.h>

namespace bsdf {

namespace {

constexpr double kU32Max = 4294967295.0;  // 2^32 - 1, the cumulative tables' scale

// A vector on a side; a vector in the surface plane belongs to both.
inline bool on_side(Vec3 v, int side) { return side > 0 ? v.z >= 0 : v.z <= 0; }

// Lambertian extraction thresholds (xml-format.md §9).
constexpr double kTreeMinDiffuse = 0.01 / kPi, kTreeMaxDiffuse = 1.5 / kPi;
constexpr double kMatrixMinDiffuse = 0.01 / kPi;
constexpr double kDropBelow = 0.001;

// A cumulative table over K bins (klems.md §10, tensor-tree.md §9.3 step 4):
// cuml[0] = 0, cuml[k] = round(S_k * (2^32-1)/T), cuml[K] = 2^32-1.
std::vector<std::uint32_t> cumulate(const std::vector<double>& w, double total) {
    std::vector<std::uint32_t> c(w.size() + 1);
    double s = 0;
    c[0] = 0;
    for (std::size_t k = 1; k < w.size(); ++k) {
        s += w[k - 1];
        c[k] = std::uint32_t(std::min(kU32Max, s * (kU32Max / total) + 0.5));
    }
    c[w.size()] = 0xffffffffu;
    return c;
}

// Largest k in [0, K) with cuml[k] <= t, and the fraction of the way to cuml[k+1].
inline std::size_t draw(const std::vector<std::uint32_t>& cuml, double r, double& f) {
    const double rt = std::clamp(r, 0.0, 1.0) * kU32Max;
    const std::uint32_t t = std::uint32_t(rt);
    const std::size_t K = cuml.size() - 1;
    std::size_t k = std::size_t(std::upper_bound(cuml.begin(), cuml.begin() + K, t) - cuml.begin());
    k = k == 0 ? 0 : k - 1;
    const double den = double(cuml[k + 1]) - double(cuml[k]);
    f = den > 0 ? std::clamp((rt - cuml[k]) / den, 0.0, 1.0) : 0.0;
    return k;
}

// Luminance shares of a colour in Radiance's sharp RGB space (tensor-tree.md
// §7.2, klems.md §8): c_ch = RGB_ch * g_ch with g the luminance of each unit
// sharp primary, so that c_R + c_G + c_B = Y.
std::array<double, 3> sharp_shares(double X, double Y, double Z) {
    const double R = 1.2694 * X - 0.0988 * Y - 0.1706 * Z;
    const double G = -0.8364 * X + 1.8006 * Y + 0.0357 * Z;
    const double B = 0.0297 * X - 0.0315 * Y + 1.0018 * Z;
    return {R * 0.3791, G * 0.5769, B * 0.0440};
}

// CIE XYZ of luminance Y at CIE 1976 (u', v') (tensor-tree.md §7.2); neutral
// (equal-energy white) where (u', v') is not a chromaticity.
Xyz xyz_from_uv(double u, double v, double Y) {
    const double den = 6 * u - 16 * v + 12;
    if (!(den > 0) || !(v > 0)) return {Y, Y, Y};
    const double x = 9 * u / den, y = 4 * v / den;
    return {x / y * Y, Y, (1 - x - y) / y * Y};
}

// ---------------------------------------------------------------- matrices

class MatrixComponent final : public BsdfComponent {
public:
    MatrixComponent(BlockDirection d, KlemsMatrix m) : BsdfComponent(d), m_(std::move(m)) {
        in_form_ = klems_incident_form(in_side());
        out_form_ = klems_exiting_form(out_side());
        raw_.assign(m_.values.begin(), m_.values.end());
    }

    // Grey extraction (klems.md §8); returns the Lambertian value.
    double extract_lambertian() {
        return subtract(*std::min_element(m_.values.begin(), m_.values.end()));
    }

    // The grey extraction as libBSDF does it next to its perturbation
    // (radiance_perturbation.h): the minimum is taken over the perturbed single-
    // precision values and subtracted in single precision without a clamp.
    // Returns that Lambertian value; eval_radiance() then uses it.
    double extract_radiance_lambertian() {
        const int ni = m_.incident.size(), no = m_.exiting.size();
        float ymin = std::numeric_limits<float>::max();
        for (int o = 0; o < no; ++o)
            for (int i = 0; i < ni; ++i)
                ymin = std::min(ymin, float(double(raw_[std::size_t(o) * ni + i]) * radiance_matrix_factor(ni, no, i, o)));
        radiance_ymin_ = double(ymin) > kMatrixMinDiffuse ? ymin : 0.0f;
        return kPi * double(radiance_ymin_);
    }

    // Coloured extraction (klems.md §8): the per-channel minima of the sharp-RGB
    // shares over all entries; their sum is taken from Y, no upper cut-off.
    double extract_lambertian(const KlemsMatrix& X, const KlemsMatrix& Z) {
        std::array<double, 3> m{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::max()};
        for (std::size_t k = 0; k < m_.values.size(); ++k) {
            const auto c = sharp_shares(X.values[k], m_.values[k], Z.values[k]);
            for (int ch = 0; ch < 3; ++ch) m[ch] = std::min(m[ch], c[ch]);
        }
        return subtract(m[0] + m[1] + m[2]);
    }

    // Takes ymin from every entry if it is worth it (> 0.01/pi); returns the
    // Lambertian value. eval_radiance() subtracts the same minimum unless
    // extract_radiance_lambertian() replaces it.
    double subtract(double ymin) {
        if (!(ymin > kMatrixMinDiffuse)) return 0.0;
        for (double& v : m_.values) v = std::max(0.0, v - ymin);
        radiance_ymin_ = float(ymin);
        return kPi * ymin;
    }

    void finish() {
        const int ni = m_.incident.size(), no = m_.exiting.size();
        max_hemi_ = 0;
        // Per-slice cumulative tables, built once: normal (per incident patch over
        // exiting patches) and reversed (per exiting patch over incident patches).
        normal_.resize(ni);
        for (int i = 0; i < ni; ++i) {
            std::vector<double> w(no);
            double t = 0;
            for (int o = 0; o < no; ++o) t += (w[o] = m_.at(o, i) * m_.exiting.lambda(o));
            max_hemi_ = std::max(max_hemi_, t);
            normal_[i] = {t, t > 0 ? cumulate(w, t) : std::vector<std::uint32_t>{}};
        }
        reversed_.resize(no);
        for (int o = 0; o < no; ++o) {
            std::vector<double> w(ni);
            double t = 0;
            for (int i = 0; i < ni; ++i) t += (w[i] = m_.at(o, i) * m_.incident.lambda(i));
            reversed_[o] = {t, t > 0 ? cumulate(w, t) : std::vector<std::uint32_t>{}};
        }
    }

    // Incident and exiting patches of a pair (klems.md §9); false if none.
    bool patches(Vec3 in, Vec3 out, int& a, int& b) const {
        a = m_.incident.patch_of(in_form_, in);
        b = m_.exiting.patch_of(out_form_, out);
        if (a < 0 && b < 0) {  // reversed transmission query
            a = m_.incident.patch_of(in_form_, out);
            b = m_.exiting.patch_of(out_form_, in);
        }
        return a >= 0 && b >= 0;
    }

    double eval(Vec3 in, Vec3 out) const override {
        int a, b;
        return patches(in, out, a, b) ? m_.at(b, a) : 0.0;
    }

    double eval_radiance(Vec3 in, Vec3 out) const override {
        int a, b;
        if (!patches(in, out, a, b)) return 0.0;
        const int ni = m_.incident.size(), no = m_.exiting.size();
        const float v = raw_[std::size_t(b) * ni + a] - radiance_ymin_;
        return radiance_perturb(v, radiance_matrix_factor(ni, no, a, b));
    }

    const std::pair<double, std::vector<std::uint32_t>>* slice(Vec3 in, bool& reversed) const {
        const int a = m_.incident.patch_of(in_form_, in);
        reversed = false;
        if (a >= 0) return &normal_[a];
        const int b = m_.exiting.patch_of(out_form_, in);
        if (b < 0) return nullptr;
        reversed = true;
        return &reversed_[b];
    }

    double direct_hemi(Vec3 in) const override {
        bool rev;
        const auto* s = slice(in, rev);
        return s ? s->first : 0.0;
    }

    Vec3 sample(Vec3 in, double r, Point2 u) const override {
        bool rev;
        const auto* s = slice(in, rev);
        if (!s || s->second.empty()) return {};
        double f;
        const int k = int(draw(s->second, r, f));
        return rev ? m_.incident.patch_direction(in_form_, k, u) : m_.exiting.patch_direction(out_form_, k, u);
    }

    double resolution(Vec3 in, Vec3 out) const override {
        int a, b;
        if (!patches(in, out, a, b)) return kPi;
        return std::min(m_.incident.lambda(a), m_.exiting.lambda(b));
    }

    Resolution resolution(Vec3 in) const override {
        const int a = m_.incident.patch_of(in_form_, in);
        const KlemsBasis& other = a >= 0 ? m_.exiting : m_.incident;
        Resolution r{std::numeric_limits<double>::max(), 0};
        for (int k = 0; k < other.size(); ++k) {
            r.min = std::min(r.min, other.lambda(k));
            r.max = std::max(r.max, other.lambda(k));
        }
        return r;
    }

    double hemi_hemi() const override {
        double s = 0;
        for (int o = 0; o < m_.exiting.size(); ++o)
            for (int i = 0; i < m_.incident.size(); ++i) s += m_.at(o, i) * m_.exiting.lambda(o) * m_.incident.lambda(i);
        return s / kPi;
    }

    double min_resolution() const override { return std::min(m_.incident.min_lambda(), m_.exiting.min_lambda()); }
    bool is_tree() const override { return false; }

private:
    KlemsMatrix m_;
    std::vector<float> raw_;     // the stored values in single precision, as libBSDF holds them
    float radiance_ymin_ = 0;    // the minimum eval_radiance() subtracts
    KlemsForm in_form_, out_form_;
    std::vector<std::pair<double, std::vector<std::uint32_t>>> normal_, reversed_;
};

// ---------------------------------------------------------------- trees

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
            std::lock_guard<std::mutex> lock(mutex_);
            auto it = cache_.find(key);
            if (it != cache_.end()) return it->second;
        }
        auto made = std::make_shared<TreeCdf>(build(mask, fixed, reversed));
        std::lock_guard<std::mutex> lock(mutex_);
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
    mutable std::mutex mutex_;
    mutable std::unordered_map<std::uint64_t, std::shared_ptr<const TreeCdf>> cache_;
};

// Cosine-weighted direction on a side (tensor-tree.md §11: S2D of a uniform
// square point, lifted).
Vec3 cosine_direction(Point2 u, int side) { return exiting_from_square(u, side); }

constexpr BlockDirection kOrder[] = {BlockDirection::TransmissionFront, BlockDirection::TransmissionBack,
                                     BlockDirection::ReflectionFront, BlockDirection::ReflectionBack};
inline int idx(BlockDirection d) { return int(d); }

// SplitMix64: seeds per work item (deterministic, thread independent).
struct SplitMix {
    std::uint64_t s;
    std::uint64_t next() {
        std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return double(next() >> 11) * (1.0 / 9007199254740992.0); }
};

inline double radical_inverse2(std::uint32_t n) {
    n = (n << 16) | (n >> 16);
    n = ((n & 0x00ff00ffu) << 8) | ((n & 0xff00ff00u) >> 8);
    n = ((n & 0x0f0f0f0fu) << 4) | ((n & 0xf0f0f0f0u) >> 4);
    n = ((n & 0x33333333u) << 2) | ((n & 0xccccccccu) >> 2);
    n = ((n & 0x55555555u) << 1) | ((n & 0xaaaaaaaau) >> 1);
    return double(n) * (1.0 / 4294967296.0);
}

inline double frac(double x) { return x - std::floor(x); }

}  // namespace

// ---------------------------------------------------------------- Bsdf

Bsdf::Bsdf(const BsdfDocument& doc, Spectrum spectrum) : doc_(doc), spectrum_(spectrum) {
    is_tree_ = bsdf::is_tree(doc.structure);
    rank_ = doc.rank();
    bool any = false;
    std::array<double, 4> radiance_extracted{};
    for (BlockDirection d : kOrder) {
        const DataBlock* b = doc.find(d, spectrum);
        if (!b && spectrum == Spectrum::Visible) b = doc.find(d, Spectrum::CieY);
        if (!b) continue;
        any = true;
        present_[idx(d)] = true;
        // Chroma blocks of the same shape make the extraction coloured.
        const bool visible = spectrum == Spectrum::Visible;
        const DataBlock* ca = visible ? doc.find(d, b->is_matrix() ? Spectrum::CieX : Spectrum::CieU) : nullptr;
        const DataBlock* cb = visible ? doc.find(d, b->is_matrix() ? Spectrum::CieZ : Spectrum::CieV) : nullptr;
        if (ca && cb && (ca->is_matrix() != b->is_matrix() || cb->is_matrix() != b->is_matrix())) ca = cb = nullptr;
        if (ca && cb && b->is_matrix() &&
            (ca->matrix().values.size() != b->matrix().values.size() ||
             cb->matrix().values.size() != b->matrix().values.size()))
            ca = cb = nullptr;
        if (ca && cb) {
            // The colour data as stored (no Lambertian split) for eval_xyz.
            Chroma& ch = chroma_[idx(d)];
            if (b->is_matrix()) {
                ch.a = std::make_unique<MatrixComponent>(d, ca->matrix());
                ch.b = std::make_unique<MatrixComponent>(d, cb->matrix());
                ch.y = std::make_unique<MatrixComponent>(d, b->matrix());
            } else {
                ch.a = std::make_unique<TreeComponent>(d, ca->tree());
                ch.b = std::make_unique<TreeComponent>(d, cb->tree());
                ch.y = std::make_unique<TreeComponent>(d, b->tree());
            }
            colour_ = true;
        }
        if (b->is_matrix()) {
            auto c = std::make_unique<MatrixComponent>(d, b->matrix());
            extracted_[idx(d)] = (ca && cb) ? c->extract_lambertian(ca->matrix(), cb->matrix()) : c->extract_lambertian();
            radiance_extracted[idx(d)] = (ca && cb) ? extracted_[idx(d)] : c->extract_radiance_lambertian();
            c->finish();
            if (c->max_hemi() > kDropBelow) comp_[idx(d)] = std::move(c);
        } else {
            auto c = std::make_unique<TreeComponent>(d, b->tree());
            extracted_[idx(d)] = (ca && cb) ? c->extract_lambertian(ca->tree(), cb->tree()) : c->extract_lambertian();
            radiance_extracted[idx(d)] = extracted_[idx(d)];
            c->finish();
            if (c->max_hemi() > kDropBelow) comp_[idx(d)] = std::move(c);
        }
    }
    if (!any)
        throw InputError(FileLoc{doc.source, 0},
                         "no " + std::string(spectrum == Spectrum::Other ? "usable" : spectrum_keyword(spectrum)) +
                             " BSDF data in the document");
    // A constant transmission is reciprocal: a lone one is copied to the other
    // side (§9).
    const auto tf = idx(BlockDirection::TransmissionBack), tb = idx(BlockDirection::TransmissionFront);
    auto in_use = [&](std::array<double, 4> e) {
        if (present_[tf] && !present_[tb]) e[tb] = e[tf];
        if (present_[tb] && !present_[tf]) e[tf] = e[tb];
        return e;
    };
    diffuse_ = in_use(extracted_);
    radiance_diffuse_ = in_use(radiance_extracted);

}

Xyz Bsdf::eval_xyz(Vec3 in, Vec3 out) const {
    const double Y = eval(in, out);
    Xyz grey{Y, Y, Y};
    if (!colour_) return grey;
    const int si = in.z > 0 ? 1 : -1, so = out.z > 0 ? 1 : -1;
    BlockDirection d;
    if (si == so) {
        d = si > 0 ? BlockDirection::ReflectionBack : BlockDirection::ReflectionFront;
    } else {
        // The block whose component eval() used; with none, the side's own block.
        const BlockDirection own = si > 0 ? BlockDirection::TransmissionBack : BlockDirection::TransmissionFront;
        const BlockDirection other = si > 0 ? BlockDirection::TransmissionFront : BlockDirection::TransmissionBack;
        const BsdfComponent* used = transmission_for(si);
        d = used ? used->direction() : present_[idx(own)] ? own : other;
    }
    const Chroma& c = chroma_[idx(d)];
    if (!c.a) return grey;
    if (!c.y->is_tree()) return {c.a->eval(in, out), Y, c.b->eval(in, out)};
    // u'v' of the stored cell (tensor-tree.md §7.2); a zero Y cell is neutral.
    if (c.y->eval(in, out) <= 0) return grey;
    return xyz_from_uv(c.a->eval(in, out), c.b->eval(in, out), Y);
}

Bsdf Bsdf::load(const std::string& path, Spectrum spectrum) { return Bsdf(read_bsdf_document(path), spectrum); }
Bsdf::Bsdf(Bsdf&&) noexcept = default;
Bsdf& Bsdf::operator=(Bsdf&&) noexcept = default;
Bsdf::~Bsdf() = default;

double Bsdf::lambertian(BlockDirection d) const { return extracted_[idx(d)]; }
const BsdfComponent* Bsdf::component(BlockDirection d) const { return comp_[idx(d)].get(); }
bool Bsdf::has_block(BlockDirection d) const { return present_[idx(d)]; }

// Transmission for light arriving on `side`: its own component or the other one
// by reciprocity (xml-format.md §5.2).
const BsdfComponent* Bsdf::reflection_for(int side) const {
    return comp_[idx(side > 0 ? BlockDirection::ReflectionBack : BlockDirection::ReflectionFront)].get();
}

const BsdfComponent* Bsdf::transmission_for(int side) const {
    bool reversed;
    return transmission_for(side, reversed);
}

const BsdfComponent* Bsdf::transmission_for(int side, bool& reversed) const {
    const BsdfComponent* own = comp_[idx(side > 0 ? BlockDirection::TransmissionBack : BlockDirection::TransmissionFront)].get();
    const BsdfComponent* other = comp_[idx(side > 0 ? BlockDirection::TransmissionFront : BlockDirection::TransmissionBack)].get();
    reversed = own == nullptr;
    return own ? own : other;
}

double Bsdf::eval(Vec3 in, Vec3 out, bool radiance) const {
    const int si = in.z > 0 ? 1 : -1, so = out.z > 0 ? 1 : -1;
    const BsdfComponent* c;
    double lambertian;
    if (si == so) {
        c = reflection_for(si);
        lambertian = (radiance ? radiance_diffuse_ : diffuse_)[idx(si > 0 ? BlockDirection::ReflectionBack
                                                                           : BlockDirection::ReflectionFront)];
    } else {
        c = transmission_for(si);
        lambertian = (radiance ? radiance_diffuse_ : diffuse_)[idx(si > 0 ? BlockDirection::TransmissionBack
                                                                           : BlockDirection::TransmissionFront)];
    }
    const double lobe = !c ? 0.0 : radiance ? c->eval_radiance(in, out) : c->eval(in, out);
    return lambertian * kInvPi + lobe;
}

double Bsdf::eval(Vec3 in, Vec3 out) const { return eval(in, out, false); }

double Bsdf::eval_radiance(Vec3 in, Vec3 out) const { return eval(in, out, true); }

double Bsdf::resolution(Vec3 in, Vec3 out) const {
    const int si = in.z > 0 ? 1 : -1, so = out.z > 0 ? 1 : -1;
    const BsdfComponent* c;
    if (si == so) {
        c = reflection_for(si);
    } else {
        c = transmission_for(si);
    }
    return c ? c->resolution(in, out) : kPi;
}

Resolution Bsdf::resolution(Vec3 in) const {
    const int si = in.z > 0 ? 1 : -1;
    const BsdfComponent* parts[2] = {
        reflection_for(si),
        transmission_for(si)};
    Resolution r{std::numeric_limits<double>::max(), 0};
    bool any = false;
    for (const BsdfComponent* c : parts) {
        if (!c || c->direct_hemi(in) <= 0) continue;
        const Resolution x = c->resolution(in);
        r.min = std::min(r.min, x.min);
        r.max = std::max(r.max, x.max);
        any = true;
    }
    return any ? r : Resolution{kPi, kPi};
}

double Bsdf::direct_hemi(Vec3 in, unsigned flags) const {
    const int si = in.z > 0 ? 1 : -1;
    double total = 0;
    if ((flags & kSampleD) && (flags & kSampleR)) total += lambertian_reflectance(si);
    if ((flags & kSampleD) && (flags & kSampleT)) total += lambertian_transmittance(si);
    if ((flags & kSampleS) && (flags & kSampleR)) {
        if (const BsdfComponent* c =
                reflection_for(si))
            total += c->direct_hemi(in);
    }
    if ((flags & kSampleS) && (flags & kSampleT)) {
        if (const BsdfComponent* c = transmission_for(si)) total += c->direct_hemi(in);
    }
    return total;
}

double Bsdf::hemi_hemi(BlockDirection d) const {
    const BsdfComponent* c = comp_[idx(d)].get();
    return diffuse_[idx(d)] + (c ? c->hemi_hemi() : 0.0);
}

BsdfSample Bsdf::sample(Vec3 in, double r, Point2 u, unsigned flags) const {
    const int si = in.z > 0 ? 1 : -1;
    BsdfSample out;
    const double rd = ((flags & kSampleD) && (flags & kSampleR)) ? lambertian_reflectance(si) : 0.0;
    const double td = ((flags & kSampleD) && (flags & kSampleT)) ? lambertian_transmittance(si) : 0.0;
    const BsdfComponent* lobes[2] = {nullptr, nullptr};
    double lobe_total[2] = {0, 0};
    if ((flags & kSampleS) && (flags & kSampleR))
        lobes[0] = reflection_for(si);
    if ((flags & kSampleS) && (flags & kSampleT)) lobes[1] = transmission_for(si);
    for (int k = 0; k < 2; ++k)
        if (lobes[k]) lobe_total[k] = lobes[k]->direct_hemi(in);
    const double S = rd + td + lobe_total[0] + lobe_total[1];
    if (S <= 1e-6) return out;
    out.weight = S;
    double x = std::clamp(r, 0.0, 1.0 - 1e-16) * S;
    if (x < rd) {
        out.direction = cosine_direction(u, si);
        out.diffuse = true;
        return out;
    }
    x -= rd;
    if (x < td) {
        out.direction = cosine_direction(u, -si);
        out.diffuse = true;
        return out;
    }
    x -= td;
    for (int k = 0; k < 2; ++k) {
        if (lobe_total[k] <= 0) continue;
        if (x < lobe_total[k] || k == 1 || lobe_total[1] <= 0) {
            out.direction = lobes[k]->sample(in, std::min(x / lobe_total[k], 1.0 - 1e-16), u);
            out.component = lobes[k]->direction();
            return out;
        }
        x -= lobe_total[k];
    }
    return out;
}

BsdfDocument Bsdf::to_klems(const KlemsConversion& config) const {
    const KlemsBasis& B = KlemsBasis::of(config.basis);
    const int N = B.size();
    const int spp = std::max(1, config.samples);
    BsdfDocument out;
    out.source = doc_.source;
    out.structure = DataStructure::Columns;
    out.material = doc_.material;
    if (doc_.geometry) out.geometry = Geometry{doc_.geometry->mgf_in_metres(), "meter"};
    out.bases.push_back(B);

    struct Job {
        BlockDirection d;
        int in_side, out_side;
    };
    std::vector<Job> jobs;
    // klems.md §11 order: front reflection, back reflection, front transmission,
    // back transmission. (Back transmission is also written when it is purely
    // Lambertian, so that a diffuse-only transmitter keeps both directions.)
    auto wanted = [&](BlockDirection d) { return comp_[idx(d)] != nullptr || diffuse_[idx(d)] > 0.002; };
    if (wanted(BlockDirection::ReflectionBack)) jobs.push_back({BlockDirection::ReflectionBack, 1, 1});
    if (wanted(BlockDirection::ReflectionFront)) jobs.push_back({BlockDirection::ReflectionFront, -1, -1});
    if (wanted(BlockDirection::TransmissionBack)) jobs.push_back({BlockDirection::TransmissionBack, 1, -1});
    if (comp_[idx(BlockDirection::TransmissionFront)] || comp_[idx(BlockDirection::TransmissionBack)] ||
        diffuse_[idx(BlockDirection::TransmissionFront)] > 0.002)
        jobs.push_back({BlockDirection::TransmissionFront, -1, 1});

    std::unique_ptr<tbb::global_control> limit;
    if (config.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, config.threads);

    // Rotation of a patch index by 180 degrees of azimuth (k -> k + n/2), which
    // relates the incident and exiting forms of the same side; -1 if a band has
    // an odd patch count.
    auto rotated = [&](int p) {
        const KlemsBand& band = B.band(B.band_of(p));
        if (band.nphi == 1) return p;
        if (band.nphi % 2) return -1;
        return band.first + (p - band.first + band.nphi / 2) % band.nphi;
    };
    bool rotatable = true;
    for (int p = 0; p < N; ++p) rotatable = rotatable && rotated(p) >= 0;

    // Colour: CIE-X and CIE-Z matrices beside each Y matrix (klems.md §11).
    const bool colour = colour_;
    std::array<int, 4> first_block;  // index in out.blocks of each job's Y block
    first_block.fill(-1);
    for (std::size_t jn = 0; jn < jobs.size(); ++jn) {
        const Job job = jobs[jn];
        const KlemsForm fin = klems_incident_form(job.in_side), fout = klems_exiting_form(job.out_side);
        const int nm = colour ? 3 : 1;  // Y, X, Z
        std::vector<KlemsMatrix> mats(nm, KlemsMatrix{B, B, std::vector<double>(std::size_t(N) * N, 0.0)});
        const BsdfComponent* own = comp_[idx(job.d)].get();
        bool rev = false;
        const BsdfComponent* used = is_transmission(job.d) ? transmission_for(job.in_side, rev) : own;
        const bool cannot_sample = used && used->is_tree() && rank_ == 3 && rev;
        const int tf_first = first_block[idx(BlockDirection::TransmissionBack)];
        const bool centre = config.incidence == KlemsConversion::Incidence::PatchCentre;
        // Transposing the front-transmission matrix swaps the roles of the
        // patches, which keeps patch averages but not centre incidence.
        if (config.method == KlemsConversion::Method::Importance && cannot_sample && rotatable && tf_first >= 0 &&
            !centre) {
            // Reciprocity: f_tb(i, o) = f_tf(o, i); the tf matrix is indexed by
            // fi(o) = rot(fo(o)) and bo(i) = rot(bi(i)).
            for (int c = 0; c < nm; ++c) {
                const KlemsMatrix& tf = out.blocks[std::size_t(tf_first + c)].matrix();
                for (int b = 0; b < N; ++b)
                    for (int a = 0; a < N; ++a) mats[c].at(b, a) = tf.at(rotated(a), rotated(b));
            }
        } else if (config.method == KlemsConversion::Method::Importance && !cannot_sample) {
            const unsigned flags = kSampleS | kSampleD | (is_transmission(job.d) ? kSampleT : kSampleR);
            const std::uint64_t ns = std::uint64_t(spp) * std::uint64_t(N);
            tbb::parallel_for(0, N, [&](int i) {
                SplitMix rng{config.seed * 0x100000001B3ull + jn * 1000003ull + std::uint64_t(i) * 7919ull + 17};
                rng.next();
                const double a0 = rng.uniform(), a1 = rng.uniform();
                std::vector<double> acc(std::size_t(N) * nm, 0.0);
                for (std::uint64_t n = 0; n < ns; ++n) {
                    // (n/ns, Halton 2, Halton 3) with a random shift: a stratified
                    // 3-D point set over (lobe/cell choice, incident position).
                    auto incident = [&] {
                        double h3 = 0, f3 = 1.0 / 3;
                        for (std::uint64_t k = n; k; k /= 3, f3 /= 3) h3 += f3 * double(k % 3);
                        return B.patch_direction(fin, i, {frac(radical_inverse2(std::uint32_t(n)) + a0), frac(h3 + a1)});
                    };
                    const double r = (double(n) + rng.uniform()) / double(ns);
                    const Vec3 in = centre ? B.patch_center(fin, i) : incident();
                    const BsdfSample smp = sample(in, r, {rng.uniform(), rng.uniform()}, flags);
                    if (smp.weight <= 0) continue;
                    const int j = B.patch_of(fout, smp.direction);
                    if (j < 0) continue;
                    acc[j] += smp.weight;
                    if (colour) {
                        // The sample's colour: the chromaticity of f at the drawn pair.
                        const Xyz c = eval_xyz(in, smp.direction);
                        const double kx = c.Y > 0 ? c.X / c.Y : 1.0, kz = c.Y > 0 ? c.Z / c.Y : 1.0;
                        acc[N + j] += smp.weight * kx;
                        acc[2 * N + j] += smp.weight * kz;
                    }
                }
                for (int c = 0; c < nm; ++c)
                    for (int j = 0; j < N; ++j) mats[c].at(j, i) = acc[c * N + j] / (double(ns) * B.lambda(j));
            });
        } else {
            // bsdf2klems: the mean of f over stratified pairs of each patch pair.
            // A multiplier coprime with spp permutes the incident sequence against
            // the exiting one (the q(n) of klems.md §11).
            std::uint64_t mult = 0x9E3779B1ull % std::uint64_t(spp);
            while (spp > 1 && (mult == 0 || std::gcd(mult, std::uint64_t(spp)) != 1)) ++mult;
            tbb::parallel_for(0, N, [&](int j) {
                SplitMix rng{config.seed * 0x100000001B3ull + jn * 1000003ull + std::uint64_t(j) * 7919ull};
                rng.next();
                for (int i = 0; i < N; ++i) {
                    const double a0 = rng.uniform(), a1 = rng.uniform(), a2 = rng.uniform(), a3 = rng.uniform();
                    double sum[3] = {0, 0, 0};
                    for (int n = 0; n < spp; ++n) {
                        const std::uint32_t q = std::uint32_t((std::uint64_t(n) * mult + 1) % std::uint64_t(spp));
                        const Point2 uo{(n + a0) / spp, frac(radical_inverse2(std::uint32_t(n)) + a1)};
                        const Point2 ui{frac(radical_inverse2(q) + a2), (q + a3) / spp};
                        const Vec3 vi = centre ? B.patch_center(fin, i) : B.patch_direction(fin, i, ui);
                        const Vec3 vo = B.patch_direction(fout, j, uo);
                        if (colour) {
                            const Xyz c = eval_xyz(vi, vo);
                            sum[0] += c.Y;
                            sum[1] += c.X;
                            sum[2] += c.Z;
                        } else {
                            sum[0] += eval(vi, vo);
                        }
                    }
                    for (int c = 0; c < nm; ++c) mats[c].at(j, i) = sum[c] / spp;
                }
            });
        }
        first_block[idx(job.d)] = int(out.blocks.size());
        const Spectrum spectra[3] = {Spectrum::Visible, Spectrum::CieX, Spectrum::CieZ};
        for (int c = 0; c < nm; ++c) {
            DataBlock b;
            b.direction = job.d;
            b.spectrum = spectra[c];
            b.wavelength = std::string(spectrum_keyword(spectra[c]));
            b.data = std::move(mats[c]);
            out.blocks.push_back(std::move(b));
        }
    }
    return out;
}

}  // namespace bsdf
