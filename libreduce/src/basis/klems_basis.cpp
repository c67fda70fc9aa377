#include <libreduce/basis/klems_basis.h>
#include <libreduce/core/keyword.h>

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>

#include <libreduce/core/error.h>

namespace bsdf {

namespace {

constexpr double kDeg = kPi / 180.0;

}  // namespace

KlemsBasis::KlemsBasis(std::string name, const std::vector<double>& upper, const std::vector<int>& nphi)
    : name_(std::move(name)) {
    if (upper.empty() || upper.size() != nphi.size())
        throw UsageError("Klems basis '" + name_ + "': no bands or mismatched band lists");
    double lo = 0;
    int first = 0;
    for (std::size_t b = 0; b < upper.size(); ++b) {
        if (!(upper[b] > lo) || upper[b] > 90.0 + 1e-9)
            throw UsageError("Klems basis '" + name_ + "': band " + std::to_string(b) +
                             " has bad theta bounds");
        if (nphi[b] < 1 || (nphi[b] == 1 && b != 0))
            throw UsageError("Klems basis '" + name_ + "': band " + std::to_string(b) +
                             " has bad nPhis " + std::to_string(nphi[b]));
        bands_.push_back({lo, upper[b], nphi[b], first});
        const double c0 = std::cos(lo * kDeg), c1 = std::cos(upper[b] * kDeg);
        lambda_.push_back(kPi * (c0 * c0 - c1 * c1) / nphi[b]);
        cos_hi_.push_back(c1);
        for (int k = 0; k < nphi[b]; ++k) {
            const double beta = (k + 0.5) * 2 * kPi / nphi[b];
            edges_.push_back({std::cos(beta), std::sin(beta)});
        }
        for (int k = 0; k < nphi[b]; ++k) band_index_.push_back(int(b));
        first += nphi[b];
        lo = upper[b];
    }
    size_ = first;
}

const KlemsBasis& KlemsBasis::full() {
    static const KlemsBasis b("LBNL/Klems Full", {5, 15, 25, 35, 45, 55, 65, 75, 90},
                              {1, 8, 16, 20, 24, 24, 24, 16, 12});
    return b;
}
const KlemsBasis& KlemsBasis::half() {
    static const KlemsBasis b("LBNL/Klems Half", {6.5, 19.5, 32.5, 46.5, 61.5, 76.5, 90},
                              {1, 8, 12, 16, 20, 12, 4});
    return b;
}
const KlemsBasis& KlemsBasis::quarter() {
    static const KlemsBasis b("LBNL/Klems Quarter", {9, 27, 46, 66, 90}, {1, 8, 12, 12, 8});
    return b;
}
const KlemsBasis& KlemsBasis::of(KlemsKind kind) {
    switch (kind) {
        case KlemsKind::Half: return half();
        case KlemsKind::Quarter: return quarter();
        default: return full();
    }
}
const KlemsBasis* KlemsBasis::builtin(std::string_view name) {
    for (const KlemsBasis* b : {&full(), &half(), &quarter()})
        if (keyword_equals(name, b->name())) return b;
    return nullptr;
}

int KlemsBasis::band_of(int patch) const {
    assert(patch >= 0 && patch < size_);
    return band_index_[patch];
}

double KlemsBasis::min_lambda() const { return *std::min_element(lambda_.begin(), lambda_.end()); }

bool KlemsBasis::band_upper_equal(const KlemsBasis& o) const {
    if (bands_.size() != o.bands_.size()) return false;
    for (std::size_t b = 0; b < bands_.size(); ++b)
        if (std::fabs(bands_[b].theta_hi - o.bands_[b].theta_hi) > 1e-9 || bands_[b].nphi != o.bands_[b].nphi)
            return false;
    return true;
}

namespace {

// The azimuth margin of patch_of's fast path (the band's: kZMargin): a boundary
// direction b and v are compared by the sign of cross(b, v) = |v| sin(phi -
// beta); within 1e-9 of |v| (5e-8 degrees) the exact path decides.
constexpr double kCrossMargin2 = 1e-18;

}  // namespace

int KlemsBasis::patch_of(Vec3 v) const {
    if (!(v.z >= 0) || v.z > 1.00001 || !std::isfinite(v.x + v.y)) return -1;  // NaN and inf too
    // Branch-free counts (a direction's patch is unpredictable, so branches on it
    // would mispredict): the band is the number of upper edges at or below theta.
    const int fb = fast_band(v.z);
    if (fb < 0) return patch_of_exact(v);
    const auto b = std::size_t(fb);
    if (b == bands_.size()) return -1;
    const KlemsBand& band = bands_[b];
    if (band.nphi == 1) return band.first;
    // k = the number of boundaries beta_j = (j + 1/2) 360/n at or below phi, mod
    // n. Boundaries and v in the same half plane (y >= 0: [0, 180] degrees, as
    // atan2 gives -0 and -180 for y = -0) compare by the sign of the cross
    // product; those of the other half are all below (y < 0) or all above.
    const double r2 = v.x * v.x + v.y * v.y;
    if (!(r2 > 1e-300 && r2 < 1e300)) return patch_of_exact(v);  // the margin needs r2 finite
    const Point2* e = edges_.data() + band.first;  // this band's boundaries
    const int upper = (band.nphi + 1) / 2;            // boundaries with beta <= 180: 2k + 1 <= n
    const int j0 = v.y >= 0 ? 0 : upper, j1 = v.y >= 0 ? upper : band.nphi;
    int k = j0;
    double least = 1e300;
    for (int j = j0; j < j1; ++j) {
        const double cross = e[j].x * v.y - e[j].y * v.x;
        k += cross > 0;
        least = std::min(least, cross * cross);
    }
    if (least < kCrossMargin2 * r2) return patch_of_exact(v);
    return band.first + (k == band.nphi ? 0 : k);
}

int KlemsBasis::patch_of_exact(Vec3 v) const {
    if (!(v.z >= 0) || v.z > 1.00001 || !std::isfinite(v.x + v.y)) return -1;  // NaN and inf too
    const double theta = std::acos(std::clamp(v.z, -1.0, 1.0)) / kDeg;
    double phi = std::atan2(v.y, v.x) / kDeg;
    if (phi < 0) phi += 360.0;
    // Upper-bound search: the first band whose upper edge exceeds theta.
    for (const KlemsBand& b : bands_) {
        if (theta < b.theta_hi) {
            int k = int(phi * b.nphi / 360.0 + 0.5);
            if (k >= b.nphi) k = 0;
            return b.first + k;
        }
    }
    return -1;
}

Vec3 klems_to_front_exiting(KlemsForm form, Vec3 v) {
    switch (form) {
        case KlemsForm::FrontExiting: return v;
        case KlemsForm::BackExiting: return {v.x, v.y, -v.z};
        case KlemsForm::FrontIncident: return {-v.x, -v.y, v.z};
        case KlemsForm::BackIncident: return {-v.x, -v.y, -v.z};
    }
    return v;
}

int KlemsBasis::patch_of(KlemsForm form, Vec3 v) const {
    // A vector exactly in the plane belongs to both sides; a vector strictly on the
    // other side has no index.
    const bool front = form == KlemsForm::FrontExiting || form == KlemsForm::FrontIncident;
    if (front ? v.z < 0 : v.z > 0) return -1;
    return patch_of(klems_to_front_exiting(form, v));
}

Vec3 KlemsBasis::patch_center(int patch) const {
    const KlemsBand& b = bands_[band_of(patch)];
    const int k = patch - b.first;
    const double theta = b.theta_centre();
    const double phi = 360.0 * k / b.nphi;
    return direction_from_angles(theta * kDeg, phi * kDeg, 1);
}

Vec3 KlemsBasis::patch_center(KlemsForm form, int patch) const {
    return klems_to_front_exiting(form, patch_center(patch));
}

Vec3 KlemsBasis::patch_direction(int patch, Point2 u) const {
    const KlemsBand& b = bands_[band_of(patch)];
    const int k = patch - b.first;
    const double c0 = std::cos(b.theta_lo * kDeg), c1 = std::cos(b.theta_hi * kDeg);
    const double c2 = (1 - u.x) * c0 * c0 + u.x * c1 * c1;
    const double z = std::sqrt(std::max(0.0, c2));
    const double s = std::sqrt(std::max(0.0, 1 - z * z));
    const double phi = 2 * kPi * (k + u.y - 0.5) / b.nphi;
    return {s * std::cos(phi), s * std::sin(phi), z};
}

Vec3 KlemsBasis::patch_direction(KlemsForm form, int patch, Point2 u) const {
    return klems_to_front_exiting(form, patch_direction(patch, u));
}

}  // namespace bsdf
