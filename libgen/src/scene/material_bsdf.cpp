// Material's bsdf type (Radiance's BSDF / aBSDF materials): its lobes from the
// file at each incidence (material.h, bsdf_layer.h).
#include <libgen/scene/material.h>

#include <algorithm>
#include <cmath>

namespace bsdf {

Material Material::bsdf_file(std::string name, std::shared_ptr<const BsdfLayer> layer, const MgfMaterial& mgf) {
    Material m = basic(MaterialType::bsdf, std::move(name), Rgb::grey(1));
    m.layer_ = std::move(layer);
    m.mgf_ = mgf;
    return m;
}

Material::Choice Material::choose_layer(Vec3 d, Vec3 ng, bool unscattered) const {
    Frame f;
    if (!layer_->frame(ng, f)) return choose(Lobes{});  // the reader refuses such faces
    const Vec3 in = f.to_local(d * -1.0);
    const BsdfLayer::Parts P = layer_->parts(in, unscattered);
    Lobes L;
    L.diffuse_r = P.rd;
    L.diffuse_t = P.td;
    L.spec_r = Rgb::grey(P.sr);
    L.spec_t = Rgb::grey(P.st);
    // Not delta lobes (the tracer's specular branches are for delta lobes only).
    L.rough_r = L.rough_t = 1;
    Choice c = choose(L);
    if (P.thru > 0) {
        c.thru = P.thru;
        c.cone = P.cone;
    }
    return c;
}

ScatterSample Material::sample_layer(const Choice& C, int k, Vec3 d, Vec3 ng, double u1, double u2, double u3) const {
    ScatterSample out;
    Frame f;
    if (!layer_->frame(ng, f)) return out;
    const Vec3 in = f.to_local(d * -1.0);
    // u1's place within the lobe's interval picks the file's cell (Bsdf::sample's r).
    const double lo = C.acc[k - 1], hi = C.acc[k];
    const double r = hi > lo ? std::clamp((u1 - lo) / (hi - lo), 0.0, 1.0 - 1e-16) : 0.5;
    out.weight = C.scale;
    out.event = k == 2 ? Event::reflect : Event::transmit;
    // The lobe's component draws the cell directly: its dh (the lobe's share of
    // u1) is already in C, so Bsdf::sample's second look-up of it is not needed.
    const BsdfComponent* comp = k == 2 ? layer_->reflection(in) : layer_->transmission(in);
    const Vec3 v = comp ? comp->sample(in, r, {u2, u3}) : Vec3{};
    const bool reflected = (v.z > 0) == (in.z > 0);
    if (!(dot(v, v) > 0) || reflected != (k == 2)) {
        ScatterSample none;
        none.tint = C.tint[k];
        return none;
    }
    if (k == 3 && C.cone > 0) {
        // An aBSDF's through part (bsdf_layer.h): a transmission sample within the
        // peak's cone goes straight through, unscattered.
        const double dx = in.x + v.x, dy = in.y + v.y;
        if (dx * dx + dy * dy <= C.cone * C.cone) {
            out.direction = d;
            out.specular = true;
            out.tint = C.tint[k];
            return out;
        }
    }
    out.direction = normalize(f.to_world(v));
    out.tint = layer_->grey() ? C.tint[k] : C.tint[k] * layer_->tint(in, v);
    return out;
}

}  // namespace bsdf
