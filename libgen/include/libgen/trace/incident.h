// Incident direction cells and exiting bins of the three output bases, as genBSDF
// defines them (spec/genbsdf.md §6 and §8).
//
// Conventions. +Z points into the room; the device lies at z <= 0. A sender ray
// travels in direction D (unit); the library's incident vector is i = -D. A
// "backward" run sends light from the room side (+Z, D.z < 0), a "forward" run from
// the outside (-Z, D.z > 0). An escaping ray is binned by its final travel
// direction E alone (§8); E.z > 0 is the "face" receiver, E.z < 0 "behind".
//
// Incident cells (§6): Klems: the 145 (73, 41) patches, D = (d.x, d.y, -+d.z) with d
// uniform in projected solid angle inside the front-exiting patch; TT4: square cell
// (ix, iy) = (b div N, b mod N), D.xy = S2D((ix+s1)/N, (iy+s2)/N); TT3: incidence
// row k of N/2, D.x = 1 - (k+r1)/(N/2) with genBSDF's alternating "zipper" D.y.
// Exiting bins (§8): Klems fo(E) on the face side and fo(E.x, E.y, -E.z) behind;
// trees: floor(N*sx)*N + floor(N*sy) of (sx, sy) = D2S(E.x, E.y) on both sides.
#pragma once

#include <memory>
#include <vector>

#include <libreduce/basis/klems_basis.h>
#include <libreduce/basis/klems_patch_table.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

enum class BasisKind { klems, tree3, tree4 };

// Which aperture the light enters through (genbsdf.md §1 terminology).
enum class RunSide { backward, forward };

// Sign of D.z of the sender rays of a run: backward rays travel toward -Z.
constexpr int travel_sign(RunSide s) { return s == RunSide::backward ? -1 : 1; }

class IncidentBasis {
public:
    static IncidentBasis klems(KlemsKind kind);
    static IncidentBasis tree4(int log2_res);
    static IncidentBasis tree3(int log2_res);

    BasisKind kind() const { return kind_; }
    int log2_res() const { return log2_; }
    int res() const { return n_; }
    const KlemsBasis& klems_basis() const { return *klems_; }

    // Number of incident cells (Klems patches, N^2, N/2) and of exiting bins
    // (Klems patches, N^2 for both tree ranks).
    int incident_count() const;
    int exiting_count() const;

    // Travel direction of a sender ray of incident cell `cell`, for the stratified
    // point u in [0,1)^2 (Klems: (cos^2 theta, azimuth) parameter of the patch;
    // TT4: position in the square cell; TT3: (r1, r2) of §6.3).
    Vec3 sender_direction(int cell, Point2 u, RunSide side) const;

    // Exiting bin of an escaping travel direction E (E.z != 0), or -1 if none.
    int exit_bin(Vec3 E) const;

    // Projected solid angle of exiting bin j (Klems lambda_j, trees pi/N^2):
    // the denominator of §9.
    double exit_lambda(int j) const;
    // Projected solid angle of incident cell b, the weight of a hemispherical
    // average: Klems lambda_b, TT4 pi/N^2, TT3 the annulus of its row.
    double incident_weight(int b) const;

    // The incident cells whose sender directions are (next to) normal incidence:
    // Klems patch 0, the 4 central TT4 cells, the last TT3 row.
    std::vector<int> normal_cells() const;

private:
    static IncidentBasis tree(BasisKind kind, int log2_res);
    BasisKind kind_ = BasisKind::klems;
    const KlemsBasis* klems_ = nullptr;
    std::shared_ptr<const KlemsPatchTable> table_;  // exit_bin's lookup (klems_'s)
    int log2_ = 0, n_ = 0;
};

}  // namespace bsdf
