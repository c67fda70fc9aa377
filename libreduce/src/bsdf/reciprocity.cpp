// checkBSDF's reciprocity figures (reciprocity.h).
#include <libreduce/bsdf/reciprocity.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <libreduce/basis/tensor_coords.h>

#include "bsdf_support.h"

namespace bsdf {

namespace {

constexpr double kTiny = 1e-6;       // Radiance's FTINY
constexpr double kMatrixFloor = 1e-4;  // checkBSDF's threshold for matrix values

struct Stats {
    ReciprocityStats r;
    double sum = 0;
    void add(double a, double b) {
        if (a == 0 && b == 0) {  // checkBSDF's rdiff is 0/0 here
            ++r.skipped;
            return;
        }
        const double d = a > b ? (a - b) / a : (b - a) / b;
        if (r.pairs == 0 || d < r.min) r.min = d;
        if (r.pairs == 0 || d > r.max) r.max = d;
        sum += d;
        ++r.pairs;
    }
    ReciprocityStats done() {
        r.checked = true;
        r.mean = r.pairs ? sum / double(r.pairs) : 0.0;
        return r;
    }
};

// The quadtree hemisphere sampling of checkBSDF (qtSampBSDF): squares of the
// Shirley-Chiu square, halved until they are at most 1/16 wide and their
// projected solid angle pi*siz^2 is no larger than the data cell at a random
// point inside; that point is handed to `visit`.
template <class Visit>
void quadtree(const Bsdf& b, double x0, double y0, double siz, int side, const Vec3* v0, bsdf_internal::SplitMix& rng,
              const Visit& visit) {
    if (siz < 0.124) {
        // A random point of the square (x first, as checkBSDF draws it), on the hemisphere.
        const double x = x0 + rng.uniform() * siz, y = y0 + rng.uniform() * siz;
        const Vec3 v = exiting_from_square({x, y}, side);
        const double sa = v0 ? b.resolution(v, *v0) : b.resolution(v).min;
        if (sa >= kPi * siz * siz - kTiny) {
            visit(v);
            return;
        }
    }
    siz *= 0.5;
    quadtree(b, x0, y0, siz, side, v0, rng, visit);
    quadtree(b, x0 + siz, y0, siz, side, v0, rng, visit);
    quadtree(b, x0, y0 + siz, siz, side, v0, rng, visit);
    quadtree(b, x0 + siz, y0 + siz, siz, side, v0, rng, visit);
}

// Both directions of the pair (v0, v1).
void pair(const Bsdf& b, Vec3 v0, Vec3 v1, Stats& st) { st.add(b.eval(v1, v0), b.eval(v0, v1)); }

ReciprocityStats matrix_check(const Bsdf& b, BlockDirection d, double lambertian) {
    Stats st;
    const DataBlock* blk = b.document().find(d, b.spectrum());
    if (!blk || !blk->is_matrix()) return st.done();
    const KlemsMatrix& m = blk->matrix();
    const BsdfComponent* c = b.component(d);
    const KlemsForm fin = klems_incident_form(incident_side(d)), fout = klems_exiting_form(exiting_side(d));
    const double diffuse = lambertian * kInvPi;
    for (int i = m.incident.size(); i--;) {
        const Vec3 vin = m.incident.patch_center(fin, i);
        for (int o = m.exiting.size(); o--;) {
            const Vec3 vout = m.exiting.patch_center(fout, o);
            const double fwd = (c ? c->eval(vin, vout) : 0.0) + diffuse;
            if (fwd <= kMatrixFloor) {
                ++st.r.skipped;
                continue;
            }
            const double rev = b.eval(vout, vin);
            if (rev > kMatrixFloor)
                st.add(fwd, rev);
            else
                ++st.r.skipped;
        }
    }
    return st.done();
}

}  // namespace

ReciprocityStats reciprocity(const Bsdf& b, ReciprocityCheck check, std::uint64_t seed) {
    int side1 = 1, side2 = 1;
    BlockDirection d = BlockDirection::ReflectionBack;
    double lambertian = b.lambertian_reflectance(1);
    switch (check) {
    case ReciprocityCheck::InteriorReflection: break;
    case ReciprocityCheck::ExteriorReflection:
        side1 = side2 = -1;
        d = BlockDirection::ReflectionFront;
        lambertian = b.lambertian_reflectance(-1);
        break;
    case ReciprocityCheck::Transmission:
        // checkBSDF: the tf matrix with tLambBack (light arriving from the back).
        side1 = -1;
        d = BlockDirection::TransmissionBack;
        lambertian = b.lambertian_transmittance(-1);
        break;
    }
    if (side1 == side2 ? !b.has_block(d)
                       : !(b.has_block(BlockDirection::TransmissionBack) && b.has_block(BlockDirection::TransmissionFront)))
        return {};
    if (!b.is_tree()) return matrix_check(b, d, lambertian);
    Stats st;
    bsdf_internal::SplitMix rng{seed};
    auto diff = [&](const Vec3& v0) { return [&, v0](const Vec3& v1) { pair(b, v0, v1, st); }; };
    if (b.rank() == 3) {
        // Incident directions in the x-z plane at the finest cell pitch.
        const BsdfComponent* c = b.component(d);
        const double step = std::sqrt((c ? c->min_resolution() : kPi) / kPi);
        for (double x = 0.5 * step; x < 1; x += step) {
            const Vec3 vin{x, 0, side1 * std::sqrt(1 - x * x)};
            quadtree(b, 0, 0, 1, side2, &vin, rng, diff(vin));
        }
    } else {
        quadtree(b, 0, 0, 1, side1, nullptr, rng, [&](const Vec3& v1) {
            const int s = side1 == side2 ? (v1.z < 0 ? -1 : 1) : (v1.z > 0 ? -1 : 1);
            quadtree(b, 0, 0, 1, s, &v1, rng, diff(v1));
        });
    }
    return st.done();
}

}  // namespace bsdf
