// A surface whose scattering is given by a BSDF XML file: Radiance's `BSDF` and
// `aBSDF` material types (Radiance doc/ray.html; its m_bsdf.c), traced through
// libreduce's Bsdf (bsdf.h), which loads, evaluates and samples any such file.
//
// Conventions, as Radiance has them:
//  * The BSDF frame at a face of unit normal N and up vector U is Z = N,
//    X = normalize(U x N), Y = Z x X (libBSDF's SDcompXform). The normal is not
//    turned toward the ray: the front (+Z, the file's front) is the side N
//    points to, so a hit with dot(d, N) < 0 (material.h's Side::front) uses the
//    front parts. pkgBSDF's proxies (normal +Z, up +Y) make this the world frame.
//  * The extra diffuse arguments are added to the file's Lambertian parts: front
//    reflection, back reflection, transmission (both sides).
//  * Thickness (BSDF only; ray.html "proxied surfaces"): with a non-zero
//    thickness t the surface is a proxy for the geometry within |t| of it. A ray
//    passes through it unscattered when it has not yet been scattered (a genBSDF
//    photon starts as rcontrib's PRIMARY ray; scattered means it has had a
//    Lambertian, rough or BSDF event, Radiance's AMBIENT or SPECULAR rays) or when
//    it hits the hidden side (t > 0: the back; t < 0: the front). Otherwise the
//    BSDF scatters it, and a transmitted ray leaves from p - t N, past the
//    proxied geometry.
//  * aBSDF: no thickness, and a "through" component (compute_through in
//    m_bsdf.c): for an unscattered ray, Radiance looks for a peak of the
//    transmission around the straight-through direction (29 evaluations about
//    it); where it finds one, it sends a straight-through ray with the peak's
//    estimated coefficient and drops the transmission samples that fall within
//    the peak's cone (radius: the square root of the smallest projected solid
//    angle at this incidence). We find the peak the same way, and where there is
//    one, a transmission sample within the cone goes straight through,
//    unscattered, instead of being dropped: the transmitted energy stays the
//    file's. (Radiance's pair of estimates counts twice what falls outside the
//    cone but inside the peak's data cell: traced that way, the clear pane of
//    ../shared/data as a Klems aBSDF gave normal T 1.02 to 1.12 per incident
//    cell, against the file's 0.90.)
//
// Where we differ from Radiance, stated: rcontrib folds a non-diffuse component
// whose directional-hemispherical value is at most -st (0.02) into the diffuse
// part (sample_sdf's "below sampling threshold"); we always sample the
// component itself, so the traced lobe is the file's, with no threshold.
// Patterns and textures on the material are not supported (ignored, as for the
// other types). Colour files (CIE-X/Z matrices, u/v trees): a non-diffuse sample
// is tinted by the chromaticity of the file's whole value at the pair, and the
// Lambertian parts are traced grey (the library holds them as luminance), where
// Radiance keeps their colour: the luminance (Visible) result is exact, the
// colour of a strongly tinted diffuse file only approximate.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <libgen/scene/colour.h>
#include <libreduce/basis/vec.h>
#include <libreduce/bsdf/bsdf.h>

namespace bsdf {

struct BsdfLayerParams {
    std::string file;              // the file name as the scene gives it
    std::filesystem::path path;    // where it was found
    double thickness = 0;          // signed, scene units (0 for aBSDF)
    Vec3 up{0, 0, 1};              // world, not necessarily unit
    Rgb front_r, back_r, trans;    // extra Lambertian parts (RGB)
    bool aperture = false;         // aBSDF
};

class BsdfLayer {
public:
    BsdfLayer(std::shared_ptr<const Bsdf> bsdf, BsdfLayerParams p);

    const Bsdf& bsdf() const { return *bsdf_; }
    const BsdfLayerParams& params() const { return p_; }
    double thickness() const { return p_.thickness; }
    bool grey() const { return grey_; }

    // The BSDF frame at a face of unit normal ng (header comment); false when the
    // up vector is parallel to ng.
    bool frame(Vec3 ng, Frame& f) const;
    // Whether a ray arriving on `front` (or the back) passes through unscattered
    // (the proxy rule of the header comment).
    bool passes(bool front, bool scattered) const {
        if (p_.thickness == 0) return false;
        return !scattered || ((p_.thickness > 0) != front);
    }

    // The parts at one incidence: `in` is the local direction toward the source
    // (z > 0 on the front). Lambertian reflection and transmission (RGB, the
    // file's grey parts plus the extra ones), the non-diffuse directional-
    // hemispherical values, and for an aBSDF hit by an unscattered ray the
    // through coefficient and the radius (in the local x-y plane) of its cone.
    struct Parts {
        Rgb rd, td;
        double sr = 0, st = 0;
        double thru = 0, cone = 0;
    };
    // The file's non-diffuse reflection and transmission components for light
    // arriving on the front (in.z > 0) or the back (Bsdf::reflection_for /
    // transmission_for); nullptr where the file has none.
    const BsdfComponent* reflection(const Vec3& in) const { return bsdf_->reflection_for(in.z > 0 ? 1 : -1); }
    const BsdfComponent* transmission(const Vec3& in) const { return bsdf_->transmission_for(in.z > 0 ? 1 : -1); }
    Parts parts(Vec3 in, bool unscattered) const;

    // f(d -> wo) in 1/sr (luminance) for the travel direction d arriving at a face
    // of unit normal ng and wo leaving it, the extra Lambertian parts included.
    double eval(Vec3 d, Vec3 wo, Vec3 ng) const;
    // RGB per unit luminance of the file's value for the pair (grey without colour).
    Rgb tint(Vec3 in, Vec3 out) const;

private:
    // compute_through of m_bsdf.c: the luminous through coefficient and its cone.
    void through(Vec3 in, double& thru, double& cone) const;

    std::shared_ptr<const Bsdf> bsdf_;
    BsdfLayerParams p_;
    bool grey_ = true;
};

}  // namespace bsdf
