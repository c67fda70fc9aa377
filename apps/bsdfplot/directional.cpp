#include "directional.h"

#include <cmath>

namespace bsdfplot {

std::vector<DirectionalCurve> directional_curves(const bsdf::Bsdf& b, double step) {
    std::vector<double> thetas;
    for (int k = 0; k * step < 89.9; ++k) thetas.push_back(k * step);
    thetas.push_back(89.9);  // theta = 90 lies in the surface, on neither side
    const unsigned kT = bsdf::kSampleAll & ~unsigned(bsdf::kSampleR), kR = bsdf::kSampleAll & ~unsigned(bsdf::kSampleT);
    std::vector<DirectionalCurve> curves;
    for (int side : {1, -1})
        for (bool transmission : {true, false})
            for (double phi : kPrincipalAzimuths) {
                DirectionalCurve c;
                c.side = side;
                c.transmission = transmission;
                c.phi = phi;
                c.theta = thetas;
                for (double t : thetas) {
                    const bsdf::Vec3 in = bsdf::direction_from_angles(t * bsdf::kPi / 180, phi * bsdf::kPi / 180, side);
                    c.value.push_back(b.direct_hemi(in, transmission ? kT : kR));
                }
                curves.push_back(std::move(c));
            }
    return curves;
}

}  // namespace bsdfplot
