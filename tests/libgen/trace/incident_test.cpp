#include <doctest/doctest.h>

#include <cmath>

#include <libgen/trace/incident.h>
#include <libgen/trace/rng.h>
#include <libreduce/basis/tensor_coords.h>

using namespace bsdf;

TEST_CASE("incident: Klems sender rays of patch b are library incident patch b") {
    const IncidentBasis basis = IncidentBasis::klems(KlemsKind::Full);
    const KlemsBasis& kb = KlemsBasis::full();
    Rng rng(3);
    for (int b = 0; b < basis.incident_count(); ++b) {
        for (int s = 0; s < 8; ++s) {
            const Point2 u{rng.uniform(), rng.uniform()};
            const Vec3 back = basis.sender_direction(b, u, RunSide::backward);
            const Vec3 fwd = basis.sender_direction(b, u, RunSide::forward);
            CHECK(back.z < 0);
            CHECK(fwd.z > 0);
            // genbsdf.md §6.1: backward = incident patch of tf/rf (front incident
            // form of i = -D), forward = of tb/rb (back incident form).
            CHECK(kb.patch_of(KlemsForm::FrontIncident, -back) == b);
            CHECK(kb.patch_of(KlemsForm::BackIncident, -fwd) == b);
            // Straight through: the escaping direction falls in the same bin.
            CHECK(basis.exit_bin(back) == b);
            CHECK(basis.exit_bin(fwd) == b);
        }
    }
}

TEST_CASE("incident: TT4 sender cell is the rank-4 incident cell, straight through is diagonal") {
    const int g = 3, n = 1 << g;
    const IncidentBasis basis = IncidentBasis::tree4(g);
    CHECK(basis.incident_count() == n * n);
    CHECK(basis.exiting_count() == n * n);
    Rng rng(5);
    for (int b = 0; b < n * n; ++b) {
        const Point2 u{rng.uniform(), rng.uniform()};
        for (RunSide side : {RunSide::backward, RunSide::forward}) {
            const Vec3 D = basis.sender_direction(b, u, side);
            CHECK(std::fabs(length(D) - 1) < 1e-12);
            const Vec3 i = -D, o = D;  // straight through
            const GridCell c = rank4_cell(i, o, n);
            CHECK(c[0] * n + c[1] == b);
            CHECK(c[2] * n + c[3] == b);
            CHECK(basis.exit_bin(o) == b);
        }
    }
}

TEST_CASE("incident: TT3 rows and the zipper") {
    const int g = 4, n = 1 << g;
    const IncidentBasis basis = IncidentBasis::tree3(g);
    CHECK(basis.incident_count() == n / 2);
    Rng rng(9);
    for (int k = 0; k < n / 2; ++k) {
        for (int s = 0; s < 20; ++s) {
            const Point2 u{rng.uniform(), rng.uniform()};
            const Vec3 D = basis.sender_direction(k, u, RunSide::backward);
            const GridCell c = rank3_cell(-D, D, n);
            // Row k up to the zipper's D.y (at most 1/N), which can push a
            // direction at the row's edge one row toward grazing (§6.3).
            CHECK((c[0] == k || c[0] == k - 1));
            // Straight through lands in column N-1-row, and the zipper alternates the row.
            const int j = basis.exit_bin(D);
            CHECK(j / n == n - 1 - c[0]);
            CHECK(j % n == (k % 2 == 0 ? n / 2 : n / 2 - 1));
        }
    }
}

TEST_CASE("incident: weights are projected solid angles summing to pi") {
    for (const IncidentBasis& b : {IncidentBasis::klems(KlemsKind::Full), IncidentBasis::klems(KlemsKind::Quarter),
                                   IncidentBasis::tree4(4), IncidentBasis::tree3(5)}) {
        double in = 0, out = 0;
        for (int i = 0; i < b.incident_count(); ++i) in += b.incident_weight(i);
        for (int j = 0; j < b.exiting_count(); ++j) out += b.exit_lambda(j);
        CHECK(in == doctest::Approx(kPi).epsilon(1e-9));
        CHECK(out == doctest::Approx(kPi).epsilon(1e-9));
    }
    CHECK(IncidentBasis::klems(KlemsKind::Full).normal_cells() == std::vector<int>{0});
    CHECK(IncidentBasis::tree4(2).normal_cells() == std::vector<int>{5, 6, 9, 10});
    CHECK(IncidentBasis::tree3(4).normal_cells() == std::vector<int>{7});
}
