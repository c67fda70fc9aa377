// The queryable BSDF of a document (seed paper §4; spec/tensor-tree.md §7-12,
// klems.md §8-11, xml-format.md §5.2, §9): evaluation, projected-solid-angle
// resolution, directional-hemispherical and hemispherical-hemispherical totals,
// Monte-Carlo sampling, and resampling to a Klems basis.
//
// Conventions (spec/README.md): right-handed local frame, +Z = front = Radiance's
// interior side; both vectors point away from the surface. A vector with z > 0
// is on the front. Components use Radiance's slots, named by the XML block they
// come from (bsdf_document.h): rf = "Reflection Back" (front reflection),
// rb = "Reflection Front", tf = "Transmission Back" (light arriving on +Z),
// tb = "Transmission Front" (light arriving on -Z). A transmission query from a
// side whose own component is missing uses the other one by reciprocity, except
// that a rank-3 tree cannot be sampled or integrated from its non-native side.
//
// At construction a Lambertian part is extracted from every component
// (xml-format.md §9): trees lose their grey minimum if 0.01/pi < min < 1.5/pi,
// matrices if min > 0.01/pi; a component whose remaining maximum
// directional-hemispherical value is <= 0.001 is dropped (its Lambertian part
// stays). eval() adds the Lambertian parts back (value/pi).
//
// Colour: eval() and the totals are luminous (CIE Y, or the chosen spectrum's
// band). eval_xyz() adds colour where the file has it: CIE-X and CIE-Z matrices
// of the Y matrix's size (klems.md §7) or CIE-u and CIE-v trees (tensor-tree.md
// §7.2); grey parts are equal-energy white (x = y = 1/3). Coloured components
// lose the sum of their per-channel sharp-RGB minima as the Lambertian part
// (klems.md §8, tensor-tree.md §7.3); eval_xyz evaluates the stored data as a
// whole, so it does not need the rebuilt chroma of the residual lobe.
//
// All const member functions may be called from several threads at once (the
// per-slice sampling tables of trees are cached under a mutex).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <libreduce/xml/bsdf_document.h>
#include <libreduce/basis/klems_basis.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

// Query / sampling flags, bit values as Radiance's bsdf.h (tensor-tree.md §10).
enum SampleFlags : unsigned {
    kSampleR = 1,   // reflection
    kSampleT = 2,   // transmission
    kSampleS = 4,   // non-diffuse ("specular") part: the matrix or tree
    kSampleD = 8,   // diffuse (Lambertian) part
    kSampleAll = 15,
};

// Projected solid angle range (sr) around a direction.
struct Resolution {
    double min = kPi, max = kPi;
};

// CIE 1931 tristimulus BSDF values (1/sr).
struct Xyz {
    double X = 0, Y = 0, Z = 0;
};

// What sample() drew.
struct BsdfSample {
    Vec3 direction;        // exiting, pointing away from the surface; zero if nothing could be drawn
    double weight = 0;     // total albedo S of the requested parts for this incidence
    bool diffuse = false;  // drawn from a Lambertian part
    std::optional<BlockDirection> component;  // the non-diffuse lobe it came from
};

// One non-diffuse component: a Klems matrix or a tensor tree, in its canonical
// orientation (incident_side(direction), exiting_side(direction)).
class BsdfComponent {
public:
    virtual ~BsdfComponent() = default;
    BlockDirection direction() const { return direction_; }
    int in_side() const { return incident_side(direction_); }
    int out_side() const { return exiting_side(direction_); }

    // Value (1/sr) for a pair on the component's sides; a transmission pair with
    // the sides exactly reversed is answered by reciprocity; 0 otherwise.
    virtual double eval(Vec3 in, Vec3 out) const = 0;
    // The same with Radiance's position-specific perturbation (radiance_perturbation.h).
    virtual double eval_radiance(Vec3 in, Vec3 out) const = 0;
    // Directional-hemispherical value for incident `in` (on the native side, or
    // reversed for transmission); 0 where it cannot be computed.
    virtual double direct_hemi(Vec3 in) const = 0;
    // Draws an exiting direction: r in [0,1) picks the cell/patch, u places it.
    // Zero vector if the distribution is empty.
    virtual Vec3 sample(Vec3 in, double r, Point2 u) const = 0;
    // Projected solid angle of the cell/patch pair holding (in, out).
    virtual double resolution(Vec3 in, Vec3 out) const = 0;
    // Range over the distribution for incident `in`.
    virtual Resolution resolution(Vec3 in) const = 0;
    // Hemispherical-hemispherical value (1/pi)*integral f cos cos.
    virtual double hemi_hemi() const = 0;
    // Maximum directional-hemispherical value (after Lambertian extraction).
    double max_hemi() const { return max_hemi_; }
    // Smallest projected solid angle of the data.
    virtual double min_resolution() const = 0;
    virtual bool is_tree() const = 0;

protected:
    explicit BsdfComponent(BlockDirection d) : direction_(d) {}
    BlockDirection direction_;
    double max_hemi_ = 0;
};

// Klems conversion parameters (klems.md §11).
//
// Both methods estimate the Klems value M[j][i] = (1/(lambda_i lambda_j)) times
// the integral of f cos cos over incident patch i and exiting patch j.
// Uniform is bsdf2klems's estimator: the mean of f over `samples` stratified
// direction pairs per patch pair. Importance (the default) draws `samples` x N
// stratified incident directions per incident patch, samples each exiting
// direction from the BSDF itself (Hilbert / patch tables), and bins the weights
// into exiting patches: the same expectation, but narrow peaks (straight-through
// transmission, specular lobes) are resolved without noise and every row sum
// (directional-hemispherical value) is the exact patch average. A rank-3 tree
// cannot be sampled from its non-native side; that transmission matrix is
// obtained from the other one by reciprocity.
//
// Incidence says where in an incident patch the source is evaluated. With
// PatchAverage (the default, klems.md §11) the incident directions cover the
// patch, so a matrix column is the patch average and its directional-
// hemispherical value is the source's averaged over the patch. With PatchCentre
// every incident direction is the patch's <Theta>/<Phi> centre
// (KlemsBasis::patch_center), so the column is the source's scattering from that
// one direction binned into exiting patches, and its directional-hemispherical
// value is the source's own at the centre. The two differ where the source
// changes within a patch (a blind's cut-off angle inside a 10-degree band).
struct KlemsConversion {
    enum class Method { Importance, Uniform };
    enum class Incidence { PatchAverage, PatchCentre };
    KlemsKind basis = KlemsKind::Full;
    Incidence incidence = Incidence::PatchAverage;
    int samples = 1024;          // -n: samples per patch pair
    Method method = Method::Importance;
    std::uint64_t seed = 1;      // results depend on (seed, component, patch) only
    int threads = 0;             // 0: all cores; the result does not depend on it
};

class Bsdf {
public:
    // Builds the components of `doc` for one spectrum (Visible = CIE Y; Solar
    // and others use their own blocks). Throws InputError if the document has
    // no block of that spectrum.
    explicit Bsdf(const BsdfDocument& doc, Spectrum spectrum = Spectrum::Visible);
    static Bsdf load(const std::string& path, Spectrum spectrum = Spectrum::Visible);
    Bsdf(Bsdf&&) noexcept;
    Bsdf& operator=(Bsdf&&) noexcept;
    ~Bsdf();

    const BsdfDocument& document() const { return doc_; }
    Spectrum spectrum() const { return spectrum_; }
    bool is_tree() const { return is_tree_; }
    int rank() const { return rank_; }
    bool has_colour() const { return colour_; }

    // f(in, out) in 1/sr, Lambertian parts included (xml-format.md §5.2).
    double eval(Vec3 in, Vec3 out) const;
    // f(in, out) as Radiance's SDevalBSDF returns it: the Lambertian parts plus
    // the non-diffuse value scaled by libBSDF's position-specific factor (up to
    // +-0.03 % for matrices, +-0.02 % for trees; radiance_perturbation.h), in
    // single precision. For grey data it matches libBSDF to the last digit: a
    // matrix's Lambertian part is then the minimum of the perturbed values, as
    // libBSDF takes it (it differs from lambertian() by up to 3e-4 relative).
    // With colour the Lambertian parts are this library's (klems.md §8), so
    // values can differ from libBSDF's by about 1e-4 relative.
    double eval_radiance(Vec3 in, Vec3 out) const;
    // The same with colour, CIE XYZ (see the header comment).
    Xyz eval_xyz(Vec3 in, Vec3 out) const;
    // Projected solid angle (sr) of the data cell holding the pair; pi where only
    // diffuse parts apply.
    double resolution(Vec3 in, Vec3 out) const;
    // Range of projected solid angles of the parts reachable from `in`.
    Resolution resolution(Vec3 in) const;
    // Directional-hemispherical value for light incident along `in` (SDdirectHemi).
    double direct_hemi(Vec3 in, unsigned flags = kSampleAll) const;
    // Hemispherical-hemispherical value of one XML component, Lambertian included.
    double hemi_hemi(BlockDirection d) const;
    // Draws an exiting direction for incident `in` (tensor-tree.md §12): r picks
    // the part and the cell, u positions it; weight = total albedo.
    BsdfSample sample(Vec3 in, double r, Point2 u, unsigned flags = kSampleAll) const;

    // Lambertian hemispherical values per side: reflectance of the front (+Z) and
    // back, and transmittance for light arriving on the front / back.
    double lambertian_reflectance(int side) const {
        return diffuse_[std::size_t(side > 0 ? BlockDirection::ReflectionBack : BlockDirection::ReflectionFront)];
    }
    double lambertian_transmittance(int side) const {
        return diffuse_[std::size_t(side > 0 ? BlockDirection::TransmissionBack : BlockDirection::TransmissionFront)];
    }
    // The Lambertian part extracted from a component (0 when the block is absent).
    double lambertian(BlockDirection d) const;
    // The non-diffuse component of a block, nullptr if absent or dropped.
    const BsdfComponent* component(BlockDirection d) const;
    // Whether the document has a block for this direction (even if dropped).
    bool has_block(BlockDirection d) const;
    // The document's block for this direction in this Bsdf's spectrum (Visible:
    // CIE-Y when there is no Visible block), nullptr if none.
    const DataBlock* data_block(BlockDirection d) const;

    // Resampled to a Klems matrix per component (klems.md §11): components in the
    // order rf, rb, tf, tb, each only when present; values include the
    // Lambertian parts. With colour, CIE-X and CIE-Z matrices follow each Y
    // matrix. Material, dimensions and geometry (in metres) are copied.
    BsdfDocument to_klems(const KlemsConversion& config) const;

    // The non-diffuse component answering light arriving on `side` (+1: +Z):
    // reflection of that side; transmission of that side, or the other one by
    // reciprocity (reversed = true) when it is missing; nullptr if none. What
    // direct_hemi() and sample() use for their non-diffuse parts.
    const BsdfComponent* reflection_for(int side) const;
    const BsdfComponent* transmission_for(int side) const;

private:
    const BsdfComponent* transmission_for(int side, bool& reversed) const;
    double eval(Vec3 in, Vec3 out, bool radiance) const;
    BsdfDocument doc_;
    Spectrum spectrum_;
    bool is_tree_ = false, colour_ = false;
    int rank_ = 4;
    std::array<std::unique_ptr<BsdfComponent>, 4> comp_;  // indexed by BlockDirection
    std::array<double, 4> extracted_{};                   // Lambertian extracted per block
    std::array<bool, 4> present_{};
    // Colour data as stored (no Lambertian split), per block: X and Z matrices
    // or u' and v' trees, with the raw Y for the chromaticity of trees.
    struct Chroma {
        std::unique_ptr<BsdfComponent> a, b, y;
    };
    std::array<Chroma, 4> chroma_;
    // Lambertian parts in use per block (indexed by BlockDirection): those
    // extracted, with a lone transmission's copied to the other side (§9); and
    // the same as libBSDF extracts them, for eval_radiance().
    std::array<double, 4> diffuse_{}, radiance_diffuse_{};
};

}  // namespace bsdf
