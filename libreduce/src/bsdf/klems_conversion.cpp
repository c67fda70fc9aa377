// Bsdf::to_klems: any BSDF resampled to a Klems basis (klems.md §11), patch
// averages or patch centres, by importance sampling or uniform pairs.
#include <libreduce/bsdf/bsdf.h>

#include <cmath>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include "bsdf_support.h"

namespace bsdf {

using namespace bsdf_internal;

namespace {

// What one output matrix (with its colour companions) is computed from.
struct MatrixJob {
    const Bsdf& bsdf;
    const KlemsBasis& B;
    KlemsForm fin, fout;
    const KlemsConversion& config;
    std::size_t jn;  // the job's number: part of every seed
    bool centre;     // centre incidence
    bool colour;     // CIE-X and CIE-Z beside Y
};

// Rotation of a patch index by 180 degrees of azimuth (k -> k + n/2), which
// relates the incident and exiting forms of the same side; -1 if a band has an
// odd patch count.
int rotated(const KlemsBasis& B, int p) {
    const KlemsBand& band = B.band(B.band_of(p));
    if (band.nphi == 1) return p;
    if (band.nphi % 2) return -1;
    return band.first + (p - band.first + band.nphi / 2) % band.nphi;
}

// Importance: per incident patch, stratified incident directions and exiting
// directions sampled from the BSDF, binned into exiting patches.
void importance_matrices(const MatrixJob& job, unsigned flags, std::vector<KlemsMatrix>& mats) {
    const KlemsBasis& B = job.B;
    const int N = B.size(), nm = int(mats.size());
    const std::uint64_t ns = std::uint64_t(std::max(1, job.config.samples)) * std::uint64_t(N);
    tbb::parallel_for(0, N, [&](int i) {
        SplitMix rng{job.config.seed * 0x100000001B3ull + job.jn * 1000003ull + std::uint64_t(i) * 7919ull + 17};
        rng.next();
        const double a0 = rng.uniform(), a1 = rng.uniform();
        std::vector<double> acc(std::size_t(N) * nm, 0.0);
        for (std::uint64_t n = 0; n < ns; ++n) {
            // (n/ns, Halton 2, Halton 3) with a random shift: a stratified
            // 3-D point set over (lobe/cell choice, incident position).
            auto incident = [&] {
                double h3 = 0, f3 = 1.0 / 3;
                for (std::uint64_t k = n; k; k /= 3, f3 /= 3) h3 += f3 * double(k % 3);
                return B.patch_direction(job.fin, i, {frac(radical_inverse2(std::uint32_t(n)) + a0), frac(h3 + a1)});
            };
            const double r = (double(n) + rng.uniform()) / double(ns);
            const Vec3 in = job.centre ? B.patch_center(job.fin, i) : incident();
            const BsdfSample smp = job.bsdf.sample(in, r, {rng.uniform(), rng.uniform()}, flags);
            if (smp.weight <= 0) continue;
            const int j = B.patch_of(job.fout, smp.direction);
            if (j < 0) continue;
            acc[j] += smp.weight;
            if (job.colour) {
                // The sample's colour: the chromaticity of f at the drawn pair.
                const Xyz c = job.bsdf.eval_xyz(in, smp.direction);
                const double kx = c.Y > 0 ? c.X / c.Y : 1.0, kz = c.Y > 0 ? c.Z / c.Y : 1.0;
                acc[N + j] += smp.weight * kx;
                acc[2 * N + j] += smp.weight * kz;
            }
        }
        for (int c = 0; c < nm; ++c)
            for (int j = 0; j < N; ++j) mats[c].at(j, i) = acc[c * N + j] / (double(ns) * B.lambda(j));
    });
}

// bsdf2klems: the mean of f over stratified pairs of each patch pair. A
// multiplier coprime with spp permutes the incident sequence against the
// exiting one (the q(n) of klems.md §11).
void uniform_matrices(const MatrixJob& job, std::vector<KlemsMatrix>& mats) {
    const KlemsBasis& B = job.B;
    const int N = B.size(), nm = int(mats.size()), spp = std::max(1, job.config.samples);
    std::uint64_t mult = 0x9E3779B1ull % std::uint64_t(spp);
    while (spp > 1 && (mult == 0 || std::gcd(mult, std::uint64_t(spp)) != 1)) ++mult;
    tbb::parallel_for(0, N, [&](int j) {
        SplitMix rng{job.config.seed * 0x100000001B3ull + job.jn * 1000003ull + std::uint64_t(j) * 7919ull};
        rng.next();
        for (int i = 0; i < N; ++i) {
            const double a0 = rng.uniform(), a1 = rng.uniform(), a2 = rng.uniform(), a3 = rng.uniform();
            double sum[3] = {0, 0, 0};
            for (int n = 0; n < spp; ++n) {
                const std::uint32_t q = std::uint32_t((std::uint64_t(n) * mult + 1) % std::uint64_t(spp));
                const Point2 uo{(n + a0) / spp, frac(radical_inverse2(std::uint32_t(n)) + a1)};
                const Point2 ui{frac(radical_inverse2(q) + a2), (q + a3) / spp};
                const Vec3 vi = job.centre ? B.patch_center(job.fin, i) : B.patch_direction(job.fin, i, ui);
                const Vec3 vo = B.patch_direction(job.fout, j, uo);
                if (job.colour) {
                    const Xyz c = job.bsdf.eval_xyz(vi, vo);
                    sum[0] += c.Y;
                    sum[1] += c.X;
                    sum[2] += c.Z;
                } else {
                    sum[0] += job.bsdf.eval(vi, vo);
                }
            }
            for (int c = 0; c < nm; ++c) mats[c].at(j, i) = sum[c] / spp;
        }
    });
}

}  // namespace

BsdfDocument Bsdf::to_klems(const KlemsConversion& config) const {
    const KlemsBasis& B = KlemsBasis::of(config.basis);
    const int N = B.size();
    BsdfDocument out;
    out.source = doc_.source;
    out.structure = DataStructure::Columns;
    out.material = doc_.material;
    if (doc_.geometry) out.geometry = Geometry{doc_.geometry->mgf_in_metres(), "meter"};
    out.bases.push_back(B);

    struct Job {
        BlockDirection d;
        int in_side, out_side;
    };
    std::vector<Job> jobs;
    // klems.md §11 order: front reflection, back reflection, front transmission,
    // back transmission. (Back transmission is also written when it is purely
    // Lambertian, so that a diffuse-only transmitter keeps both directions.)
    auto wanted = [&](BlockDirection d) { return comp_[idx(d)] != nullptr || diffuse_[idx(d)] > 0.002; };
    if (wanted(BlockDirection::ReflectionBack)) jobs.push_back({BlockDirection::ReflectionBack, 1, 1});
    if (wanted(BlockDirection::ReflectionFront)) jobs.push_back({BlockDirection::ReflectionFront, -1, -1});
    if (wanted(BlockDirection::TransmissionBack)) jobs.push_back({BlockDirection::TransmissionBack, 1, -1});
    if (comp_[idx(BlockDirection::TransmissionFront)] || comp_[idx(BlockDirection::TransmissionBack)] ||
        diffuse_[idx(BlockDirection::TransmissionFront)] > 0.002)
        jobs.push_back({BlockDirection::TransmissionFront, -1, 1});

    std::unique_ptr<tbb::global_control> limit;
    if (config.threads > 0)
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, config.threads);
    bool rotatable = true;
    for (int p = 0; p < N; ++p) rotatable = rotatable && rotated(B, p) >= 0;

    // Colour: CIE-X and CIE-Z matrices beside each Y matrix (klems.md §11).
    const bool colour = colour_;
    std::array<int, 4> first_block;  // index in out.blocks of each job's Y block
    first_block.fill(-1);
    for (std::size_t jn = 0; jn < jobs.size(); ++jn) {
        const Job job = jobs[jn];
        const int nm = colour ? 3 : 1;  // Y, X, Z
        std::vector<KlemsMatrix> mats(nm, KlemsMatrix{B, B, std::vector<double>(std::size_t(N) * N, 0.0)});
        const BsdfComponent* own = comp_[idx(job.d)].get();
        bool rev = false;
        const BsdfComponent* used = is_transmission(job.d) ? transmission_for(job.in_side, rev) : own;
        const bool cannot_sample = used && used->is_tree() && rank_ == 3 && rev;
        const int tf_first = first_block[idx(BlockDirection::TransmissionBack)];
        const bool centre = config.incidence == KlemsConversion::Incidence::PatchCentre;
        const MatrixJob mj{*this, B, klems_incident_form(job.in_side), klems_exiting_form(job.out_side),
                           config, jn, centre, colour};
        // Transposing the front-transmission matrix swaps the roles of the
        // patches, which keeps patch averages but not centre incidence.
        if (config.method == KlemsConversion::Method::Importance && cannot_sample && rotatable && tf_first >= 0 &&
            !centre) {
            // Reciprocity: f_tb(i, o) = f_tf(o, i); the tf matrix is indexed by
            // fi(o) = rot(fo(o)) and bo(i) = rot(bi(i)).
            for (int c = 0; c < nm; ++c) {
                const KlemsMatrix& tf = out.blocks[std::size_t(tf_first + c)].matrix();
                for (int b = 0; b < N; ++b)
                    for (int a = 0; a < N; ++a) mats[c].at(b, a) = tf.at(rotated(B, a), rotated(B, b));
            }
        } else if (config.method == KlemsConversion::Method::Importance && !cannot_sample) {
            importance_matrices(mj, kSampleS | kSampleD | (is_transmission(job.d) ? kSampleT : kSampleR), mats);
        } else {
            uniform_matrices(mj, mats);
        }
        first_block[idx(job.d)] = int(out.blocks.size());
        // The band converted (a Solar source gives Solar blocks); CIE-X/Z with Visible only.
        const Spectrum spectra[3] = {spectrum_ == Spectrum::CieY ? Spectrum::Visible : spectrum_, Spectrum::CieX,
                                     Spectrum::CieZ};
        for (int c = 0; c < nm; ++c) {
            DataBlock b;
            b.direction = job.d;
            b.spectrum = spectra[c];
            b.wavelength = std::string(spectrum_keyword(spectra[c]));
            b.data = std::move(mats[c]);
            out.blocks.push_back(std::move(b));
        }
    }
    return out;
}

}  // namespace bsdf
