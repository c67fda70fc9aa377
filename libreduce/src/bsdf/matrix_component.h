// A Klems matrix as a component of the BSDF library (klems.md §8-10): lookup,
// Lambertian extraction, cumulative sampling tables in both directions, and
// libBSDF's point values. Not installed; only src/bsdf/ includes it.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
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

}  // namespace bsdf::bsdf_internal
