// A lookup table in front of KlemsBasis::patch_of, for the tracer's binning of
// every escaping path (about 10 % of a Klems run's time before it).
//
// The square [-1, 1)^2 of (x, y) is cut into kCells x kCells squares, a byte
// each (the table of the full basis, 64 KiB, stays in a core's caches; a basis
// of 255 patches or more gets no table and every lookup goes to patch_of). A
// square holds a patch when it lies inside one band's ring (by sin theta, with a
// margin of 1e-9) and, for every azimuth boundary of that band, on one side of
// the boundary's line, clear of it by 2e-9 times the square's farthest corner
// radius (twice patch_of's 1e-9 |v|, and a line's distance is least at a
// corner): every (x, y) in the square then has that azimuth index, at any |v|.
// A lookup takes the band from z, as patch_of does (a vector near a band edge,
// outside [-1, 1)^2, or with the square's patch not in its band, goes to
// patch_of), so the result is patch_of's, hence patch_of_exact's, for every
// vector (klems_patch_table_test).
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
        // The square's coordinates, used only inside [0, kCells) (so (x, y) lies in
        // the square: truncation of a value below 0 would round it up into square 0).
        const double fx = (v.x + 1) * (0.5 * kCells), fy = (v.y + 1) * (0.5 * kCells);
        if (!cells_.empty() && fx >= 0 && fx < kCells && fy >= 0 && fy < kCells) {
            const int p = cells_[std::size_t(fy) * kCells + std::size_t(fx)];  // kNone: in no band
            if (p != kNone && p >= band.first && p < band.first + band.nphi) return p;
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
