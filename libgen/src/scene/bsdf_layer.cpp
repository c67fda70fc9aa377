// Radiance's BSDF / aBSDF materials (doc/ray.html; m_bsdf.c), see bsdf_layer.h.
#include <libgen/scene/bsdf_layer.h>

#include <algorithm>
#include <cmath>

namespace bsdf {

namespace {

constexpr double kFtiny = 1e-6;

bool is_grey_rgb(Rgb c) {
    const double hi = std::max({c.r, c.g, c.b}), lo = std::min({c.r, c.g, c.b});
    return hi - lo <= 1e-3 * std::fabs(hi);
}

}  // namespace

BsdfLayer::BsdfLayer(std::shared_ptr<const Bsdf> bsdf, BsdfLayerParams p) : bsdf_(std::move(bsdf)), p_(std::move(p)) {
    grey_ = !bsdf_->has_colour() && is_grey_rgb(p_.front_r) && is_grey_rgb(p_.back_r) && is_grey_rgb(p_.trans);
}

bool BsdfLayer::frame(Vec3 ng, Frame& f) const {
    const Vec3 x = cross(p_.up, ng);
    const double len = length(x);
    if (!(len > 1e-9 * std::max(length(p_.up), 1e-300))) return false;
    f.n = ng;
    f.s = x * (1 / len);
    f.t = cross(f.n, f.s);
    return true;
}

BsdfLayer::Parts BsdfLayer::parts(Vec3 in, bool unscattered) const {
    Parts P;
    const int side = in.z > 0 ? 1 : -1;
    P.rd = Rgb::grey(bsdf_->lambertian_reflectance(side)) + (side > 0 ? p_.front_r : p_.back_r);
    P.td = Rgb::grey(bsdf_->lambertian_transmittance(side)) + p_.trans;
    if (const BsdfComponent* c = reflection(in)) P.sr = c->direct_hemi(in);
    if (const BsdfComponent* c = transmission(in)) P.st = c->direct_hemi(in);
    if (p_.aperture && unscattered && P.st > 0) through(in, P.thru, P.cone);
    return P;
}

void BsdfLayer::through(Vec3 in, double& thru, double& cone) const {
    // m_bsdf.c compute_through: the 29 directions of its table about the
    // straight-through direction -in, spaced by the square root of the
    // transmission component's smallest projected solid angle.
    static constexpr float kCheck[29][2] = {
        {0, 0},      {-0.6f, 0},     {0, 0.6f},     {0, -0.6f},    {0.6f, 0},     {-0.6f, 0.6f},
        {-0.6f, -0.6f}, {0.6f, 0.6f}, {0.6f, -0.6f}, {-1.2f, 0},    {0, 1.2f},     {0, -1.2f},
        {1.2f, 0},   {-1.2f, 1.2f},  {-1.2f, -1.2f}, {1.2f, 1.2f},  {1.2f, -1.2f}, {-1.8f, 0},
        {0, 1.8f},   {0, -1.8f},     {1.8f, 0},     {-1.8f, 1.8f}, {-1.8f, -1.8f}, {1.8f, 1.8f},
        {1.8f, -1.8f}, {-2.4f, 0},   {0, 2.4f},     {0, -2.4f},    {2.4f, 0},
    };
    thru = cone = 0;
    const int side = in.z > 0 ? 1 : -1;
    const BsdfComponent* c = transmission(in);  // its own side's, else the other's (m_bsdf.c)
    if (!c) return;
    const double min_psa = c->min_resolution();
    const double rad = std::sqrt(min_psa);
    struct Peak {
        double y;
        Vec3 dir;
    };
    Peak ps[29];
    for (int i = 0; i < 29; ++i) {
        ps[i].dir = normalize(Vec3{-in.x + kCheck[i][0] * rad, -in.y + kCheck[i][1] * rad, -in.z});
        ps[i].y = bsdf_->eval(in, ps[i].dir);
    }
    std::stable_sort(ps, ps + 29, [](const Peak& a, const Peak& b) { return a.y > b.y; });
    if (ps[0].y <= kFtiny) return;
    double vpeak = 0, vypeak = 0, tomsum = 0, tomsurr = 0;
    int ns = 0;
    for (int i = 0; i < 29; ++i) {
        if (i && ps[i].y == ps[i - 1].y) continue;  // a duplicate sample
        const double tomega = bsdf_->resolution(in, ps[i].dir);
        if (tomega > 1.5 * min_psa || vypeak > 8.0 * ps[i].y * ns) {
            if (i == 0) return;  // the straight-through direction is not a peak
            tomsurr += tomega;
            continue;
        }
        vpeak += ps[i].y * tomega;
        tomsum += tomega;
        vypeak += ps[i].y;
        ++ns;
    }
    if (tomsurr <= kFtiny) return;  // no surround, no peak
    if ((vypeak / ns - bsdf_->lambertian_transmittance(side) / kPi) * tomsum < 0.0005) return;
    thru = vpeak;
    cone = std::sqrt(bsdf_->resolution(in).min);
}

double BsdfLayer::eval(Vec3 d, Vec3 wo, Vec3 ng) const {
    Frame f;
    if (!frame(ng, f)) return 0;
    const Vec3 in = f.to_local(d * -1.0), out = f.to_local(wo);
    const double extra = (in.z > 0) == (out.z > 0) ? luminance(in.z > 0 ? p_.front_r : p_.back_r) : luminance(p_.trans);
    return bsdf_->eval(in, out) + extra * kInvPi;
}

Rgb BsdfLayer::tint(Vec3 in, Vec3 out) const {
    if (!bsdf_->has_colour()) return Rgb::grey(1);
    const Xyz v = bsdf_->eval_xyz(in, out);
    if (!(v.Y > 0)) return Rgb::grey(1);
    const double s = v.X + v.Y + v.Z;
    const Rgb c = rgb_from_xy({v.X / s, v.Y / s}, 1.0);
    return c;
}

}  // namespace bsdf
