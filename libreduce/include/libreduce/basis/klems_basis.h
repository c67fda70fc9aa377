// Klems angle bases: LBNL/Klems Full (145 patches), Half (73), Quarter (41) and
// bases defined in a file (spec/klems.md §1-5, xml-format.md §6.1).
//
// Conventions. Theta is the polar angle from the surface normal, bands run from
// the normal outward, and within a band patch k is centred on azimuth 360*k/n
// degrees, counter-clockwise from +X toward +Y seen from +Z (patch 0 straddles
// +X). A polar angle exactly on a band boundary belongs to the outer band.
//
// Every vector points away from the surface (spec/README.md). The primitive is
// the front-exiting index fo(v) of a vector with v.z >= 0; the other three
// orientation forms reduce to it (klems.md §3):
//   front exiting  fo(o) = fo(o)                 (o.z >= 0)
//   back exiting   bo(o) = fo(o.x, o.y, -o.z)    (o.z <= 0)
//   front incident fi(i) = fo(-i.x, -i.y, i.z)   (i.z >= 0)
//   back incident  bi(i) = fo(-i.x, -i.y, -i.z)  (i.z <= 0)
// Incident vectors are thus indexed by their propagation direction -i, so
// straight-through transmission (o = -i) and mirror reflection both fall on the
// matrix diagonal. Components use (klems.md §3):
//   XML "Transmission Back"  (Radiance tf): fi(i), bo(o)
//   XML "Transmission Front" (Radiance tb): bi(i), fo(o)
//   XML "Reflection Back"    (Radiance rf): fi(i), fo(o)
//   XML "Reflection Front"   (Radiance rb): bi(i), bo(o)
// A vector on the wrong side of the surface for a form has index -1.
#pragma once

#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include <libreduce/basis/vec.h>

namespace bsdf {

enum class KlemsKind { Full, Half, Quarter };

// The four orientation forms of klems.md §3.
enum class KlemsForm { FrontExiting, BackExiting, FrontIncident, BackIncident };

// Form for an incident vector on side `side` (+1 front, z > 0; -1 back).
constexpr KlemsForm klems_incident_form(int side) {
    return side > 0 ? KlemsForm::FrontIncident : KlemsForm::BackIncident;
}
// Form for an exiting vector on side `side`.
constexpr KlemsForm klems_exiting_form(int side) {
    return side > 0 ? KlemsForm::FrontExiting : KlemsForm::BackExiting;
}

// One theta band: [theta_lo, theta_hi) degrees, nphi patches starting at `first`.
struct KlemsBand {
    double theta_lo = 0, theta_hi = 0;
    int nphi = 1;
    int first = 0;
    // The band's <Theta>: 0 for the polar cap (one patch from 0 degrees), else
    // the midpoint of the bounds.
    double theta_centre() const { return nphi == 1 && theta_lo == 0 ? 0.0 : 0.5 * (theta_lo + theta_hi); }
};

class KlemsBasis {
public:
    // The built-in bases (always known, never read from a file).
    static const KlemsBasis& full();
    static const KlemsBasis& half();
    static const KlemsBasis& quarter();
    static const KlemsBasis& of(KlemsKind kind);
    // The built-in basis with this name, compared case-insensitively
    // ("LBNL/Klems Full" ...), or nullptr.
    static const KlemsBasis* builtin(std::string_view name);

    KlemsBasis() = default;
    // A basis from band upper bounds (degrees; band 0 starts at 0, the last should
    // end at 90) and patch counts. Throws UsageError when the bands are not
    // increasing, a count is < 1, or a count of 1 is used outside band 0
    // (xml-format.md §6.1 rules; the reader adds file and line).
    KlemsBasis(std::string name, const std::vector<double>& upper_theta_deg, const std::vector<int>& nphi);

    const std::string& name() const { return name_; }
    int size() const { return size_; }  // number of patches
    int band_count() const { return int(bands_.size()); }
    const KlemsBand& band(int b) const { return bands_[b]; }
    const std::vector<KlemsBand>& bands() const { return bands_; }
    int band_of(int patch) const;

    // Projected solid angle of a patch, pi*(cos^2 t0 - cos^2 t1)/n (klems.md §4).
    // The lambdas of a basis covering the hemisphere sum to pi.
    double lambda(int patch) const { return lambda_[band_of(patch)]; }
    double min_lambda() const;

    // Front-exiting index of a unit vector (klems.md §2); -1 if v.z < 0. The
    // result is patch_of_exact's for every v: a fast path (v.z against the
    // cosines of the band edges, the azimuth by cross products with the
    // boundaries) hands every vector within a margin of an edge, far above the
    // fast path's errors, to the exact one.
    int patch_of(Vec3 v) const;
    // The unit (x, y) direction of the azimuth boundary of patch k of a band at
    // (k + 1/2) 360/n degrees (between patch k and k + 1), as patch_of uses it.
    Point2 boundary(int patch) const { return edges_[std::size_t(patch)]; }
    // patch_of's band for a vector of this z (>= 0): the number of band upper
    // edges at or below theta (band_count() when beyond the last), or -1 when z
    // is within the fast path's margin of an edge (patch_of_exact decides).
    int fast_band(double z) const {
        const std::size_t nb = cos_hi_.size();
        std::size_t b = 0;
        bool near = false;
        for (std::size_t i = 0; i < nb; ++i) {
            const double c = cos_hi_[i];
            b += z <= c;
            near |= std::fabs(z - c) <= kZMargin;
        }
        return near ? -1 : int(b);
    }
    // The definition: theta = acos(v.z) and phi = atan2(v.y, v.x) in degrees,
    // the first band whose upper edge exceeds theta, k = int(phi n / 360 + 0.5)
    // (n: 0). Tests compare the two.
    int patch_of_exact(Vec3 v) const;
    // Index in a given orientation form; -1 for a vector on the wrong side.
    int patch_of(KlemsForm form, Vec3 v) const;

    // Representative direction of a patch in the front-exiting form: theta = band
    // centre (the <Theta> value: 0 for the polar cap, else the midpoint of the
    // bounds), phi = 360*k/n.
    Vec3 patch_center(int patch) const;
    Vec3 patch_center(KlemsForm form, int patch) const;

    // Maps a uniform point u in [0,1)^2 to a direction inside the patch, uniform
    // in projected solid angle (klems.md §5 with (r0, r1) = u): cos^2 theta is
    // linear in u.x between the band bounds, phi = 360*(k + u.y - 0.5)/n degrees.
    // Stratifying u stratifies the patch. Front-exiting form.
    Vec3 patch_direction(int patch, Point2 u) const;
    // The same in any form (bo negates z, fi negates x and y, bi negates all).
    Vec3 patch_direction(KlemsForm form, int patch, Point2 u) const;

    friend bool operator==(const KlemsBasis& a, const KlemsBasis& b) {
        return a.name_ == b.name_ && a.size_ == b.size_ && a.band_upper_equal(b);
    }

private:
    // fast_band's margin. cos(edge) is within 1e-16 of the exact path's decision
    // point in z (acos and the degree conversion err by an ulp or two, and
    // |d cos / d theta| >= sin 5 deg at every inner edge of the built-in bases),
    // far inside 1e-12.
    static constexpr double kZMargin = 1e-12;
    bool band_upper_equal(const KlemsBasis& b) const;
    std::string name_;
    std::vector<KlemsBand> bands_;
    std::vector<double> lambda_;  // per band
    std::vector<int> band_index_;  // per patch
    // patch_of's fast path: per band the cosine of its upper edge; per patch (k
    // of its band) the unit vector of the boundary at (k + 1/2) 360/n degrees.
    std::vector<double> cos_hi_;
    std::vector<Point2> edges_;
    int size_ = 0;
};

// Converts a vector in the given form to the front-exiting vector the primitive
// index sees (and back: the map is its own inverse).
Vec3 klems_to_front_exiting(KlemsForm form, Vec3 v);

}  // namespace bsdf
