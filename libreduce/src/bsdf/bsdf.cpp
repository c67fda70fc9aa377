#include <libreduce/bsdf/bsdf.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <libreduce/xml/xml_reader.h>

#include "bsdf_support.h"
#include "matrix_component.h"
#include "tree_component.h"

// The Bsdf facade (bsdf.h): builds the components of a document, extracts the
// Lambertian parts, and answers evaluation, integrals and sampling through them.
namespace bsdf {

using namespace bsdf_internal;

// ---------------------------------------------------------------- Bsdf

namespace {

// The block a Bsdf of `spectrum` uses for direction d (Visible falls back to CIE-Y).
const DataBlock* band_block(const BsdfDocument& doc, BlockDirection d, Spectrum spectrum) {
    const DataBlock* b = doc.find(d, spectrum);
    if (!b && spectrum == Spectrum::Visible) b = doc.find(d, Spectrum::CieY);
    return b;
}

}  // namespace

Bsdf::Bsdf(const BsdfDocument& doc, Spectrum spectrum) : doc_(doc), spectrum_(spectrum) {
    is_tree_ = bsdf::is_tree(doc.structure);
    rank_ = doc.rank();
    bool any = false;
    std::array<double, 4> radiance_extracted{};
    for (BlockDirection d : kOrder) {
        const DataBlock* b = band_block(doc, d, spectrum);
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

const DataBlock* Bsdf::data_block(BlockDirection d) const { return band_block(doc_, d, spectrum_); }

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

}  // namespace bsdf
