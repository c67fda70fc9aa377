#include <libgen/trace/incident.h>

#include <algorithm>
#include <cassert>
#include <cmath>

#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>

namespace bsdf {

IncidentBasis IncidentBasis::klems(KlemsKind kind) {
    IncidentBasis b;
    b.kind_ = BasisKind::klems;
    b.klems_ = &KlemsBasis::of(kind);
    b.table_ = std::make_shared<const KlemsPatchTable>(*b.klems_);
    return b;
}

IncidentBasis IncidentBasis::tree(BasisKind kind, int log2_res) {
    IncidentBasis b;
    b.kind_ = kind;
    b.log2_ = log2_res;
    b.n_ = 1 << log2_res;
    return b;
}

IncidentBasis IncidentBasis::tree4(int log2_res) { return tree(BasisKind::tree4, log2_res); }
IncidentBasis IncidentBasis::tree3(int log2_res) { return tree(BasisKind::tree3, log2_res); }

int IncidentBasis::incident_count() const {
    switch (kind_) {
    case BasisKind::klems: return klems_->size();
    case BasisKind::tree4: return n_ * n_;
    case BasisKind::tree3: return n_ / 2;
    }
    return 0;
}

int IncidentBasis::exiting_count() const { return kind_ == BasisKind::klems ? klems_->size() : n_ * n_; }

Vec3 IncidentBasis::sender_direction(int cell, Point2 u, RunSide side) const {
    const double s = travel_sign(side);
    switch (kind_) {
    case BasisKind::klems: {
        const Vec3 d = klems_->patch_direction(cell, u);
        return {d.x, d.y, s * d.z};
    }
    case BasisKind::tree4: {
        const int ix = cell / n_, iy = cell % n_;
        return exiting_from_square({(ix + u.x) / n_, (iy + u.y) / n_}, travel_sign(side));
    }
    case BasisKind::tree3: {
        // §6.3: row k covers horizontal components (1 - (k+1)/(N/2), 1 - k/(N/2)];
        // the small Dy alternates in sign from row to row.
        const int half = n_ / 2;
        const double dx = 1 - (cell + u.x) / half;
        const double dy = std::min(1.0 / n_, std::sqrt(std::max(0.0, 1 - dx * dx))) * (cell % 2 == 0 ? 1 : -1) * u.y;
        const double dz = std::sqrt(std::max(0.0, 1 - dx * dx - dy * dy));
        return {dx, dy, s * dz};
    }
    }
    return {};
}

int IncidentBasis::exit_bin(Vec3 E) const {
    if (kind_ == BasisKind::klems) {
        if (E.z > 0) return table_->patch_of(E);
        if (E.z < 0) return table_->patch_of(Vec3{E.x, E.y, -E.z});
        return -1;
    }
    const Point2 sq = disk_to_square({E.x, E.y});
    return coord_to_index(sq.x, n_) * n_ + coord_to_index(sq.y, n_);
}

double IncidentBasis::exit_lambda(int j) const {
    return kind_ == BasisKind::klems ? klems_->lambda(j) : kPi / (double(n_) * n_);
}

double IncidentBasis::incident_weight(int b) const {
    switch (kind_) {
    case BasisKind::klems: return klems_->lambda(b);
    case BasisKind::tree4: return kPi / (double(n_) * n_);
    case BasisKind::tree3: {
        const int half = n_ / 2;
        const double s_hi = 1 - double(b) / half, s_lo = 1 - double(b + 1) / half;
        return kPi * (s_hi * s_hi - s_lo * s_lo);
    }
    }
    return 0;
}

std::vector<int> IncidentBasis::normal_cells() const {
    switch (kind_) {
    case BasisKind::klems: return {0};
    case BasisKind::tree4: {
        const int h = n_ / 2;
        return {(h - 1) * n_ + h - 1, (h - 1) * n_ + h, h * n_ + h - 1, h * n_ + h};
    }
    case BasisKind::tree3: return {n_ / 2 - 1};
    }
    return {};
}

}  // namespace bsdf
