// A lookup table in front of KlemsBasis::patch_of, for the tracer's binning of
// every escaping path (about 10 % of a Klems run's time before it).
//
// The unit disk of (x, y) is cut into kCells x kCells squares, a byte each (the
// table of the full basis, 64 KiB, stays in a core's caches; a basis of 255
// patches or more gets no table). A square holds a patch when it lies inside one band's ring (by sin theta, with a margin) and,
// for every azimuth boundary of that band, on one side of the boundary's line
// with a margin of 2e-9 (the same relative margin as patch_of's fast path): the
// patch of every vector whose (x, y) falls in the square then has that azimuth
// index. A lookup takes the band from z, as patch_of does (a vector near a band
// edge, or with the square's patch not in its band, goes to patch_of), so the
// result is patch_of's, hence patch_of_exact's, for every vector
// (klems_patch_table_test).
#pragma once

#include <cstdint>
#include <vector>

#include <libreduce/basis/klems_basis.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

class KlemsPatchTable {
public:
    static constexpr int kCells = 256;
    static constexpr std::uint8_t kNone = 255;  // a square without a patch

    // Keeps a reference to `basis`, which must outlive the table.
    explicit KlemsPatchTable(const KlemsBasis& basis);

    // KlemsBasis::patch_of(v).
    int patch_of(Vec3 v) const {
        if (!(v.z >= 0) || v.z > 1.00001 || !std::isfinite(v.x + v.y)) return -1;
        const int b = basis_.fast_band(v.z);
        if (b < 0) return basis_.patch_of(v);  // near a band edge
        if (b >= basis_.band_count()) return -1;
        const KlemsBand& band = basis_.band(b);
        if (band.nphi == 1) return band.first;
        const double h = 0.5 * kCells;
        const auto ix = static_cast<unsigned>(int((v.x + 1) * h)), iy = static_cast<unsigned>(int((v.y + 1) * h));
        if (ix < unsigned(kCells) && iy < unsigned(kCells)) {
            const int p = cells_[std::size_t(iy) * kCells + ix];  // kNone (255) is in no band
            if (p >= band.first && p < band.first + band.nphi) return p;
        }
        return basis_.patch_of(v);
    }

    // The share of the disk's squares that hold a patch (the rest go to patch_of).
    double resolved_share() const;

private:
    const KlemsBasis& basis_;
    std::vector<std::uint8_t> cells_;  // patch, or kNone
};

}  // namespace bsdf
