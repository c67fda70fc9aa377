// Noise metrics of BSDF files (issue 11): how far sampling noise and tree
// reduction leave a file from the BSDF it estimates. Used by scripts/bench-noise.
//
// F is the flux fraction of a bin (in, out): for Klems M[o][i] * lambda_o (the
// exiting patch's projected solid angle), for trees f * pi/N^2 on the full
// N x N per-hemisphere Shirley-Chiu grid (tensor-tree.md §2-4), N being the finest
// cell of the two files unless --grid gives log2 N. Reduced trees are resampled to
// that grid as TensorTree::to_grid does; a tree finer than the grid is averaged
// over each grid cell (flux is kept, where to_grid would read the cell centre).
// The sums are taken over the boxes on which both trees are constant, so no grid
// is held in memory (a 2^7 grid would be 1 GiB per block).
// dh_i = sum_j F_ij is the directional-hemispherical value of incident cell i.
//
//   noise_metrics two-seed A.xml B.xml [--grid G]
//       two runs with different seeds; per block
//       F_rms  = sqrt(sum (A-B)^2/2) / sqrt(sum ((A+B)/2)^2)   (one run's relative noise)
//       dh_rms = sqrt(mean_i (dhA_i - dhB_i)^2 / 2)           (standard error of dh, RMS over i)
//   noise_metrics against A.xml REF.xml [--ref-f-rms-t X --ref-f-rms-r Y | --ref-scale K] [--grid G]
//       per block: raw = sqrt(sum (A-REF)^2) / sqrt(sum REF^2), and with the
//       reference's own one-run F_rms given (X for transmission, Y for
//       reflection), sqrt(raw^2 - X^2); --ref-scale K says the reference has K
//       times A's samples, hence 1/K of its variance: raw / sqrt(1 + 1/K).
//       For Radiance's genBSDF, whose runs repeat their sample positions.
//   noise_metrics tree-error T.xml REF.xml [--pairs N] [--seed S] [--common-grid]
//       per block: sqrt(mean (fT - fR)^2) / sqrt(mean fR^2) over N (default 1e5)
//       random direction pairs, each direction uniform in projected solid angle
//       over its hemisphere, f the BSDF value (Bsdf::eval, Lambertian parts
//       included); the seed (default 1) fixes the pairs. Files of different
//       resolutions differ most where the BSDF is a peak (straight-through
//       transmission: its cell pair is 16x smaller at one more level), whatever
//       their noise; --common-grid compares two trees of one rank at the coarser
//       of their full resolutions instead: f at a pair is the tree's average over
//       the grid cell holding it (raw tree values, Lambertian parts included).
//   noise_metrics size T.xml       per block: stored values, zero values
//   noise_metrics --self-test      checks the formulas on synthetic documents
//
// One line per Visible block the files share, in the first file's order:
// "Transmission Back v1 [v2]".
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

#include <libreduce/basis/shirley_chiu.h>
#include <libreduce/basis/tensor_coords.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

namespace {

using namespace bsdf;

struct Usage {
    std::string msg;
};

// Sums over the bins of a pair of blocks (a, b), F values.
struct PairSums {
    double dd = 0;  // sum (a-b)^2
    double aa = 0, bb = 0;
    double mm = 0;  // sum ((a+b)/2)^2
    std::vector<double> dha, dhb;  // per incident cell
    void add(double fa, double fb, double count) {
        const double d = fa - fb, m = 0.5 * (fa + fb);
        dd += count * d * d;
        aa += count * fa * fa;
        bb += count * fb * fb;
        mm += count * m * m;
    }
    void merge(const PairSums& o) {
        dd += o.dd, aa += o.aa, bb += o.bb, mm += o.mm;
        for (std::size_t i = 0; i < dha.size(); ++i) dha[i] += o.dha[i], dhb[i] += o.dhb[i];
    }
};

PairSums klems_sums(const KlemsMatrix& a, const KlemsMatrix& b) {
    PairSums s;
    const int ni = b.incident.size(), no = b.exiting.size();
    s.dha.assign(std::size_t(ni), 0.0);
    s.dhb.assign(std::size_t(ni), 0.0);
    for (int o = 0; o < no; ++o) {
        const double lambda = b.exiting.lambda(o);
        for (int i = 0; i < ni; ++i) {
            const double fa = a.at(o, i) * lambda, fb = b.at(o, i) * lambda;
            s.add(fa, fb, 1.0);
            s.dha[std::size_t(i)] += fa;
            s.dhb[std::size_t(i)] += fb;
        }
    }
    return s;
}

// Log2 of the finest cell of a tree (its full resolution).
int tree_log2(const TensorTree& t) {
    return std::max(1, int(std::lround(-std::log2(t.min_cell_edge()))));
}

// Walks the boxes of [0,1)^R on which both trees are constant, down to the cells
// of the 2^log2 grid (where a finer tree is read at the cell centre, as
// TensorTree::to_grid reads it). Rank 3: only the live half x_in < 0.5.
class TreePairWalk {
public:
    TreePairWalk(const TensorTree& a, const TensorTree& b, int log2)
        : a_(a), b_(b), rank_(a.rank()), n_(1 << log2), cell_(1.0 / n_), scale_(kPi / (double(n_) * n_)) {}

    PairSums run() const {
        const int fan = 1 << rank_;
        const std::size_t incident = rank_ == 3 ? std::size_t(n_ / 2) : std::size_t(n_) * n_;
        std::vector<PairSums> parts(static_cast<std::size_t>(fan));
        // The root is always split: one task per child, merged in child order so
        // that the sums do not depend on the threads.
        tbb::parallel_for(0, fan, [&](int c) {
            PairSums& s = parts[std::size_t(c)];
            s.dha.assign(incident, 0.0);
            s.dhb.assign(incident, 0.0);
            TreePoint lo{};
            for (int d = 0; d < rank_; ++d) lo[d] = (c >> d) & 1 ? 0.5 : 0.0;
            box(lo, 0.5, s);
        });
        PairSums total = std::move(parts[0]);
        for (int c = 1; c < fan; ++c) total.merge(parts[std::size_t(c)]);
        return total;
    }

private:
    void box(const TreePoint& lo, double edge, PairSums& s) const {
        if (rank_ == 3 && lo[0] >= 0.5) return;  // dead half
        TreePoint p{};
        for (int d = 0; d < rank_; ++d) p[d] = lo[d] + 0.5 * edge;
        const TreeCell ca = a_.lookup_cell(p), cb = b_.lookup_cell(p);
        // Leaf cells are dyadic boxes: one holding the centre and no smaller than
        // this box contains it.
        if (edge > cell_ && (ca.edge < edge || cb.edge < edge)) {
            const double h = 0.5 * edge;
            for (int c = 0; c < (1 << rank_); ++c) {
                TreePoint q = lo;
                for (int d = 0; d < rank_; ++d)
                    if ((c >> d) & 1) q[d] += h;
                box(q, h, s);
            }
            return;
        }
        const int k = int(std::lround(edge * n_));  // grid cells per dimension in the box
        // At a grid cell a finer tree is averaged over it.
        TreePoint hi{};
        for (int d = 0; d < rank_; ++d) hi[d] = lo[d] + edge;
        const double va = ca.edge < edge ? a_.box_average(lo, hi) : double(ca.value);
        const double vb = cb.edge < edge ? b_.box_average(lo, hi) : double(cb.value);
        const double fa = va * scale_, fb = vb * scale_;
        s.add(fa, fb, std::pow(double(k), rank_));
        const double out_cells = double(k) * k;
        const int i0 = int(std::lround(lo[0] * n_));
        if (rank_ == 3) {
            for (int i = i0; i < i0 + k; ++i) {
                s.dha[std::size_t(i)] += out_cells * fa;
                s.dhb[std::size_t(i)] += out_cells * fb;
            }
            return;
        }
        const int j0 = int(std::lround(lo[1] * n_));
        for (int i = i0; i < i0 + k; ++i)
            for (int j = j0; j < j0 + k; ++j) {
                const std::size_t x = std::size_t(i) * n_ + j;
                s.dha[x] += out_cells * fa;
                s.dhb[x] += out_cells * fb;
            }
    }

    const TensorTree &a_, &b_;
    int rank_, n_;
    double cell_, scale_;
};

std::string block_name(BlockDirection d) { return std::string(direction_name(d)); }

// The Visible blocks of `a` that `b` has too, each direction once, in a's order.
std::vector<BlockDirection> shared_blocks(const BsdfDocument& a, const BsdfDocument& b) {
    std::vector<BlockDirection> out;
    for (const DataBlock& blk : a.blocks) {
        if (blk.spectrum != Spectrum::Visible || !b.find(blk.direction, Spectrum::Visible)) continue;
        if (std::find(out.begin(), out.end(), blk.direction) == out.end()) out.push_back(blk.direction);
    }
    if (out.empty()) throw InputError(a.source + " and " + b.source + " share no Visible block");
    return out;
}

// F sums of one shared block; `log2` <= 0: the finer file's resolution.
PairSums block_sums(const BsdfDocument& a, const BsdfDocument& b, BlockDirection d, int log2) {
    const DataBlock &x = *a.find(d, Spectrum::Visible), &y = *b.find(d, Spectrum::Visible);
    const std::string name = block_name(d);
    if (x.is_matrix() != y.is_matrix())
        throw InputError(a.source + ": " + name + " is " + (x.is_matrix() ? "a Klems matrix" : "a tree") + ", in " +
                         b.source + " " + (y.is_matrix() ? "a Klems matrix" : "a tree"));
    if (x.is_matrix()) {
        const KlemsMatrix &m = x.matrix(), &r = y.matrix();
        if (!(m.incident == r.incident) || !(m.exiting == r.exiting))
            throw InputError(a.source + ": " + name + " has the basis " + m.incident.name() + " / " +
                             m.exiting.name() + ", " + b.source + " " + r.incident.name() + " / " +
                             r.exiting.name());
        return klems_sums(m, r);
    }
    const TensorTree &t = x.tree(), &u = y.tree();
    if (t.rank() != u.rank())
        throw InputError(a.source + ": " + name + " is a rank-" + std::to_string(t.rank()) + " tree, in " +
                         b.source + " rank " + std::to_string(u.rank()));
    if (t.empty() || u.empty()) throw InputError((t.empty() ? a.source : b.source) + ": " + name + " is empty");
    const int g = log2 > 0 ? log2 : std::max(tree_log2(t), tree_log2(u));
    return TreePairWalk(t, u, g).run();
}

struct Line {
    BlockDirection direction;
    std::vector<double> values;
};

double dh_rms_two_seed(const PairSums& s) {
    double sum = 0;
    for (std::size_t i = 0; i < s.dha.size(); ++i) {
        const double d = s.dha[i] - s.dhb[i];
        sum += d * d / 2;
    }
    return s.dha.empty() ? 0.0 : std::sqrt(sum / double(s.dha.size()));
}

std::vector<Line> two_seed(const BsdfDocument& a, const BsdfDocument& b, int log2) {
    std::vector<Line> out;
    for (BlockDirection d : shared_blocks(a, b)) {
        const PairSums s = block_sums(a, b, d, log2);
        const double f = s.mm > 0 ? std::sqrt(s.dd / 2) / std::sqrt(s.mm) : 0.0;
        out.push_back({d, {f, dh_rms_two_seed(s)}});
    }
    return out;
}

// The reference's own noise: its one-run F_rms per kind (negative: not given),
// or the ratio K of its samples to A's (0: not given).
struct RefNoise {
    double f_rms_t = -1, f_rms_r = -1;
    double scale = 0;
};

std::vector<Line> against(const BsdfDocument& a, const BsdfDocument& ref, const RefNoise& noise, int log2) {
    std::vector<Line> out;
    for (BlockDirection d : shared_blocks(a, ref)) {
        const PairSums s = block_sums(a, ref, d, log2);
        const double raw = s.bb > 0 ? std::sqrt(s.dd / s.bb) : 0.0;
        Line line{d, {raw}};
        const double x = is_transmission(d) ? noise.f_rms_t : noise.f_rms_r;
        if (noise.scale > 0) {
            line.values.push_back(raw / std::sqrt(1 + 1 / noise.scale));
        } else if (x >= 0) {
            if (x > raw)
                std::fprintf(stderr, "noise_metrics: warning: %s: %s: the reference's F_rms %g exceeds the difference %g\n",
                             a.source.c_str(), block_name(d).c_str(), x, raw);
            line.values.push_back(std::sqrt(std::max(0.0, raw * raw - x * x)));
        }
        out.push_back(line);
    }
    return out;
}

// A direction uniform in projected solid angle on side `side` (+1: z > 0),
// from two uniform numbers (the Shirley-Chiu map preserves area).
Vec3 cosine_direction(Point2 u, int side) {
    const Point2 d = square_to_disk(u);
    const double z = std::sqrt(std::max(0.0, 1 - d.x * d.x - d.y * d.y));
    return {d.x, d.y, side * z};
}

// The average of a tree over the cell of the 2^log2 grid holding p.
double cell_average(const TensorTree& t, const TreePoint& p, int log2) {
    const TreeCell c = t.lookup_cell(p);
    const double edge = std::ldexp(1.0, -log2);
    if (c.edge >= edge) return c.value;
    TreePoint lo{}, hi{};
    for (int d = 0; d < t.rank(); ++d) {
        lo[d] = std::floor(p[d] / edge) * edge;
        hi[d] = lo[d] + edge;
    }
    return t.box_average(lo, hi);
}

std::vector<Line> tree_error(const BsdfDocument& t, const BsdfDocument& ref, long pairs, std::uint64_t seed,
                             bool common_grid) {
    const std::vector<BlockDirection> blocks = shared_blocks(t, ref);
    std::optional<Bsdf> bt, br;
    if (!common_grid) bt.emplace(t), br.emplace(ref);
    std::vector<Line> out;
    for (BlockDirection d : blocks) {
        const TensorTree *tt = nullptr, *tr = nullptr;
        int g = 0;
        if (common_grid) {
            const DataBlock &x = *t.find(d, Spectrum::Visible), &y = *ref.find(d, Spectrum::Visible);
            if (x.is_matrix() || y.is_matrix() || x.tree().rank() != y.tree().rank() || x.tree().empty() ||
                y.tree().empty())
                throw InputError(t.source + ", " + ref.source + ": " + block_name(d) +
                                 ": --common-grid needs two trees of one rank");
            tt = &x.tree(), tr = &y.tree();
            g = std::min(tree_log2(*tt), tree_log2(*tr));
        }
        // Every block draws the same pairs (mt19937_64's sequence is fixed by the
        // standard; the doubles are made here, not by a distribution).
        std::mt19937_64 rng(seed);
        auto uniform = [&] { return double(rng() >> 11) * 0x1p-53; };
        double num = 0, den = 0;
        for (long k = 0; k < pairs; ++k) {
            const double u0 = uniform(), u1 = uniform(), u2 = uniform(), u3 = uniform();
            const Vec3 in = cosine_direction({u0, u1}, incident_side(d));
            const Vec3 o = cosine_direction({u2, u3}, exiting_side(d));
            double ft, fr;
            if (common_grid) {
                const TreePoint p = tree_coords(tt->rank(), in, o);
                ft = cell_average(*tt, p, g), fr = cell_average(*tr, p, g);
            } else {
                ft = bt->eval(in, o), fr = br->eval(in, o);
            }
            num += (ft - fr) * (ft - fr);
            den += fr * fr;
        }
        out.push_back({d, {den > 0 ? std::sqrt(num / den) : 0.0}});
    }
    return out;
}

std::vector<Line> size_of(const BsdfDocument& t) {
    std::vector<Line> out;
    for (const DataBlock& blk : t.blocks) {
        if (blk.spectrum != Spectrum::Visible) continue;
        std::size_t n = 0, zeros = 0;
        auto count = [&](const auto& values) {
            n = values.size();
            zeros = std::size_t(std::count(values.begin(), values.end(), 0));
        };
        if (blk.is_matrix()) count(blk.matrix().values);
        else count(blk.tree().values());
        out.push_back({blk.direction, {double(n), double(zeros)}});
    }
    return out;
}

void print(const std::vector<Line>& lines, bool integers = false) {
    for (const Line& l : lines) {
        std::printf("%s", block_name(l.direction).c_str());
        for (double v : l.values) std::printf(integers ? " %.0f" : " %.5g", v);
        std::printf("\n");
    }
}

// ---------------------------------------------------------------- self-test

struct Checker {
    int checks = 0, failures = 0;
    // Relative tolerance; absolute when `want` is 0.
    void near(const char* what, double got, double want, double tol) {
        ++checks;
        if (!(std::fabs(got - want) <= tol * (want == 0 ? 1.0 : std::fabs(want)))) {
            ++failures;
            std::fprintf(stderr, "noise_metrics: self-test: %s: got %.9g, want %.9g\n", what, got, want);
        }
    }
};

BsdfDocument klems_doc(const KlemsBasis& basis, const std::function<double(int, int)>& value) {
    BsdfDocument doc;
    doc.structure = DataStructure::Columns;
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack}) {
        KlemsMatrix m{basis, basis, std::vector<double>(std::size_t(basis.size()) * basis.size())};
        for (int o = 0; o < basis.size(); ++o)
            for (int i = 0; i < basis.size(); ++i) m.at(o, i) = value(o, i);
        DataBlock b;
        b.direction = d;
        b.wavelength = "Visible";
        b.data = std::move(m);
        doc.blocks.push_back(std::move(b));
    }
    return doc;
}

BsdfDocument tree_doc(const TensorTree& t, const TensorTree& r) {
    BsdfDocument doc;
    doc.structure = t.rank() == 3 ? DataStructure::TensorTree3 : DataStructure::TensorTree4;
    for (BlockDirection d : {BlockDirection::TransmissionBack, BlockDirection::ReflectionBack}) {
        DataBlock b;
        b.direction = d;
        b.wavelength = "Visible";
        b.data = d == BlockDirection::TransmissionBack ? t : r;
        doc.blocks.push_back(std::move(b));
    }
    return doc;
}

// A grid of rank `rank` and resolution 2^g with pseudo-random values in [0.5, 1.5).
Grid random_grid(int rank, int g, std::uint64_t seed) {
    Grid grid(rank, g);
    std::mt19937_64 rng(seed);
    float* v = grid.data();
    for (std::size_t k = 0; k < grid.size(); ++k) v[k] = float(0.5 + double(rng() >> 11) * 0x1p-53);
    return grid;
}

// The F sums of two trees of resolution 2^tree_log2 on the 2^g grid, straight
// from TensorTree::to_grid at the finer of the two, averaged over the grid's
// cells when that is coarser.
PairSums brute_sums(const TensorTree& a, const TensorTree& b, int tree_log2, int g) {
    const int gf = std::max(g, tree_log2), rank = a.rank();
    const Grid x = a.to_grid(gf), y = b.to_grid(gf);
    const int nf = 1 << gf, n = 1 << g, k = nf / n;
    const Grid shape(rank, g);  // the coarse grid's index order
    std::vector<double> va(shape.size()), vb(shape.size());
    int c[4] = {0, 0, 0, 0}, cc[4] = {0, 0, 0, 0};
    for (c[0] = 0; c[0] < (rank == 3 ? nf / 2 : nf); ++c[0])
        for (c[1] = 0; c[1] < nf; ++c[1])
            for (c[2] = 0; c[2] < nf; ++c[2])
                for (c[3] = 0; c[3] < (rank == 4 ? nf : 1); ++c[3]) {
                    for (int d = 0; d < 4; ++d) cc[d] = c[d] / k;
                    const std::size_t i = rank == 3 ? (std::size_t(cc[0]) * n + cc[1]) * n + cc[2]
                                                    : ((std::size_t(cc[0]) * n + cc[1]) * n + cc[2]) * n + cc[3];
                    va[i] += x.at(c) / std::pow(double(k), rank);
                    vb[i] += y.at(c) / std::pow(double(k), rank);
                }
    const double scale = kPi / (double(n) * n);
    PairSums s;
    const std::size_t out_cells = std::size_t(n) * n, incident = shape.size() / out_cells;
    s.dha.assign(incident, 0.0);
    s.dhb.assign(incident, 0.0);
    for (std::size_t i = 0; i < shape.size(); ++i) {
        const double fa = va[i] * scale, fb = vb[i] * scale;
        s.add(fa, fb, 1.0);
        s.dha[i / out_cells] += fa;  // incident index: the slow dimensions (grid.h)
        s.dhb[i / out_cells] += fb;
    }
    return s;
}

int self_test() {
    Checker c;
    const std::filesystem::path dir = [] {
        std::string t = (std::filesystem::temp_directory_path() / "noise-metrics-XXXXXX").string();
        if (!mkdtemp(t.data())) throw InputError(t + ": cannot make a temporary directory");
        return std::filesystem::path(t);
    }();
    // Through the writer and reader, as the subcommands see files.
    auto round_trip = [&](const BsdfDocument& doc, const char* name) {
        WriteConfig wc;
        wc.exact_values = true;
        const std::string path = (dir / name).string();
        write_bsdf_document_file(path, doc, wc);
        return read_bsdf_document(path);
    };
    try {
        // Klems, A = c (1 + e), B = c (1 - e) with c varying per bin: every bin's
        // (A-B)/mean is 2e, so F_rms = sqrt(2) e; dh_i differs by 2e dh_i.
        const KlemsBasis& q = KlemsBasis::quarter();
        const double e = 0.03;
        auto cval = [](int o, int i) { return 0.1 + 0.01 * ((o * 7 + i * 3) % 11); };
        const BsdfDocument ka = round_trip(klems_doc(q, [&](int o, int i) { return cval(o, i) * (1 + e); }), "ka.xml");
        const BsdfDocument kb = round_trip(klems_doc(q, [&](int o, int i) { return cval(o, i) * (1 - e); }), "kb.xml");
        double dh2 = 0;
        for (int i = 0; i < q.size(); ++i) {
            double dh = 0;
            for (int o = 0; o < q.size(); ++o) dh += cval(o, i) * q.lambda(o);
            dh2 += (2 * e * dh) * (2 * e * dh) / 2;
        }
        const std::vector<Line> ks = two_seed(ka, kb, 0);
        c.near("Klems two-seed blocks", double(ks.size()), 2, 0);
        c.near("Klems two-seed F_rms", ks[0].values[0], std::sqrt(2.0) * e, 1e-12);
        c.near("Klems two-seed dh_rms", ks[0].values[1], std::sqrt(dh2 / q.size()), 1e-12);
        // Constant c: dh = c pi, so dh_rms = sqrt(2) e c pi.
        const BsdfDocument ca = klems_doc(q, [&](int, int) { return 0.2 * (1 + e); });
        const BsdfDocument cb = klems_doc(q, [&](int, int) { return 0.2 * (1 - e); });
        c.near("Klems constant dh_rms", two_seed(ca, cb, 0)[1].values[1], std::sqrt(2.0) * e * 0.2 * kPi, 1e-12);

        // against: A = 1.1 REF is 0.1 off; the reference's noise comes out.
        const BsdfDocument kr = klems_doc(q, cval);
        const BsdfDocument k11 = klems_doc(q, [&](int o, int i) { return 1.1 * cval(o, i); });
        c.near("against raw", against(k11, kr, {}, 0)[0].values[0], 0.1, 1e-12);
        c.near("against --ref-f-rms", against(k11, kr, {0.06, -1, 0}, 0)[0].values[1], 0.08, 1e-12);
        c.near("against --ref-f-rms-r", against(k11, kr, {-1, 0.08, 0}, 0)[1].values[1], 0.06, 1e-12);
        c.near("against --ref-scale 4", against(k11, kr, {-1, -1, 4}, 0)[0].values[1], 0.1 / std::sqrt(1.25), 1e-12);

        // Constant trees a, b: F_rms = |a-b|/sqrt 2 / ((a+b)/2), dh = pi v at any grid.
        const float ta = 0.3f, tb = 0.5f;
        const BsdfDocument c4a = round_trip(tree_doc(TensorTree::constant(4, ta), TensorTree::constant(4, ta)), "c4a.xml");
        const BsdfDocument c4b = round_trip(tree_doc(TensorTree::constant(4, tb), TensorTree::constant(4, tb)), "c4b.xml");
        for (int g : {0, 3}) {
            const Line l = two_seed(c4a, c4b, g)[0];
            c.near("constant tree F_rms", l.values[0], (double(tb) - ta) / std::sqrt(2.0) / (0.5 * (double(ta) + tb)), 1e-12);
            c.near("constant tree dh_rms", l.values[1], kPi * (double(tb) - ta) / std::sqrt(2.0), 1e-12);
        }
        c.near("constant tree against", against(c4b, c4a, {}, 3)[0].values[0], (double(tb) - ta) / ta, 1e-12);

        // The tree walk against to_grid, with differently structured trees (a
        // full grid, a reduced tree), at a finer and a coarser grid than the trees'.
        for (int rank : {4, 3}) {
            const int g = rank == 4 ? 2 : 3;
            Grid ga = random_grid(rank, g, 11), gb = random_grid(rank, g, 12);
            for (std::size_t k = 0; k < gb.size() / 2; ++k) gb.data()[k] = 0.7f;  // a mergeable region
            ReduceConfig rc;
            rc.percentile = 60;
            const TensorTree x = TensorTree::from_grid(ga), y = TensorTree::build(gb, rc);
            c.near("reduced test tree has branches", double(y.nodes().size() > 1), 1, 0);
            for (int gg : {1, g, g + 1}) {
                const PairSums w = TreePairWalk(x, y, gg).run(), br = brute_sums(x, y, g, gg);
                c.near(rank == 4 ? "rank-4 walk dd" : "rank-3 walk dd", w.dd, br.dd, 1e-9);
                c.near(rank == 4 ? "rank-4 walk aa" : "rank-3 walk aa", w.aa, br.aa, 1e-9);
                c.near(rank == 4 ? "rank-4 walk mm" : "rank-3 walk mm", w.mm, br.mm, 1e-9);
                double dh = 0, dhb = 0;
                for (std::size_t i = 0; i < w.dha.size(); ++i) {
                    dh += std::fabs(w.dha[i] - br.dha[i]);
                    dhb += std::fabs(br.dha[i]);
                }
                c.near(rank == 4 ? "rank-4 walk dh" : "rank-3 walk dh", dh / dhb, 0, 1e-12);
                c.near("walk incident cells", double(w.dha.size()), double(br.dha.size()), 0);
            }
        }

        // Tree error: R = 1 + 2 [x_out >= 1/2] + 4 [x_in >= 1/2] on a 2^1 grid, T
        // adds 1 where both are below 1/2. Directions uniform in projected solid
        // angle are uniform on the square, so each quadrant has weight 1/4:
        // mean R^2 = (1 + 9 + 25 + 49)/4, mean (T-R)^2 = 1/4.
        Grid gr(4, 1), gt(4, 1);
        for (int ix = 0; ix < 2; ++ix)
            for (int iy = 0; iy < 2; ++iy)
                for (int ox = 0; ox < 2; ++ox)
                    for (int oy = 0; oy < 2; ++oy) {
                        const int cell[4] = {ix, iy, ox, oy};
                        gr.ref(cell) = float(1 + 2 * ox + 4 * ix);
                        gt.ref(cell) = gr.ref(cell) + (ix == 0 && ox == 0 ? 1.0f : 0.0f);
                    }
        const TensorTree tr = TensorTree::from_grid(gr), tt = TensorTree::from_grid(gt);
        const BsdfDocument er = round_trip(tree_doc(tr, tr), "er.xml"), et = round_trip(tree_doc(tt, tt), "et.xml");
        const std::vector<Line> te = tree_error(et, er, 100000, 1, false);
        c.near("tree error, step (T)", te[0].values[0], std::sqrt(0.25 / 21), 0.02);
        c.near("tree error, step (R)", te[1].values[0], std::sqrt(0.25 / 21), 0.02);
        c.near("tree error repeats", tree_error(et, er, 100000, 1, false)[0].values[0], te[0].values[0], 0);
        c.near("tree error of itself", tree_error(er, er, 1000, 1, false)[0].values[0], 0, 0);
        c.near("tree error --common-grid, same grid", tree_error(et, er, 100000, 1, true)[0].values[0],
               te[0].values[0], 1e-12);
        // --common-grid: a 2^2 grid varying within each cell of er's 2^1 grid, with
        // er's averages there, is er at er's resolution (either way round); without
        // it the variation counts.
        Grid gf(4, 2);
        {
            int cell[4], half[4];
            for (cell[0] = 0; cell[0] < 4; ++cell[0])
                for (cell[1] = 0; cell[1] < 4; ++cell[1])
                    for (cell[2] = 0; cell[2] < 4; ++cell[2])
                        for (cell[3] = 0; cell[3] < 4; ++cell[3]) {
                            for (int d = 0; d < 4; ++d) half[d] = cell[d] / 2;
                            const int parity = (cell[0] + cell[1] + cell[2] + cell[3]) % 2;
                            gf.ref(cell) = gr.at(half) + (parity ? 0.5f : -0.5f);
                        }
        }
        const TensorTree tf = TensorTree::from_grid(gf);
        const BsdfDocument ef = round_trip(tree_doc(tf, tf), "ef.xml");
        c.near("tree error --common-grid, finer T", tree_error(ef, er, 10000, 1, true)[0].values[0], 0, 1e-7);
        c.near("tree error --common-grid, finer REF", tree_error(er, ef, 10000, 1, true)[1].values[0], 0, 1e-7);
        c.near("tree error, finer T", tree_error(ef, er, 100000, 1, false)[0].values[0], std::sqrt(0.25 / 21), 0.02);
        // A Klems file against a tree of the same constant BSDF (f = 0.3).
        const BsdfDocument kc = klems_doc(q, [](int, int) { return double(0.3f); });
        c.near("tree error, Klems vs tree", tree_error(kc, c4a, 10000, 1, false)[0].values[0], 0, 1e-6);

        // size: stored and zero values.
        Grid gz(4, 2);
        gz.data()[3] = 1;
        const std::vector<Line> sz = size_of(tree_doc(TensorTree::from_grid(gz), TensorTree::constant(4, 0)));
        c.near("size values", sz[0].values[0], 256, 0);
        c.near("size zeros", sz[0].values[1], 255, 0);
        c.near("size of a constant", sz[1].values[0], 1, 0);
    } catch (...) {
        std::filesystem::remove_all(dir);
        throw;
    }
    std::filesystem::remove_all(dir);
    if (c.failures) {
        std::fprintf(stderr, "noise_metrics: self-test: %d of %d checks failed\n", c.failures, c.checks);
        return 1;
    }
    std::printf("noise_metrics: self-test passed (%d checks)\n", c.checks);
    return 0;
}

// ---------------------------------------------------------------- command line

const char* kUsage =
    "usage: noise_metrics two-seed A.xml B.xml [--grid G]\n"
    "       noise_metrics against A.xml REF.xml [--ref-f-rms-t X --ref-f-rms-r Y | --ref-scale K] [--grid G]\n"
    "       noise_metrics tree-error T.xml REF.xml [--pairs N] [--seed S] [--common-grid]\n"
    "       noise_metrics size T.xml\n"
    "       noise_metrics --self-test\n";

double number(const std::string& opt, const char* text) {
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end || !std::isfinite(v)) throw Usage{"bad value '" + std::string(text) + "' for " + opt};
    return v;
}

int run(int argc, char** argv) {
    if (argc < 2) throw Usage{""};
    const std::string cmd = argv[1];
    if (cmd == "--self-test" && argc == 2) return self_test();
    if (cmd == "--help" || cmd == "-h") {
        std::printf("%s", kUsage);
        return 0;
    }
    std::vector<std::string> files;
    RefNoise noise;
    int grid = 0;
    long pairs = 100000;
    std::uint64_t seed = 1;
    bool common_grid = false;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a.rfind("--", 0) != 0) {
            files.push_back(a);
            continue;
        }
        if (a == "--common-grid") {
            if (cmd != "tree-error") throw Usage{a + " does not apply to " + cmd};
            common_grid = true;
            continue;
        }
        if (i + 1 >= argc) throw Usage{a + " needs a value"};
        const double v = number(a, argv[++i]);
        const bool against_opt = a == "--ref-f-rms-t" || a == "--ref-f-rms-r" || a == "--ref-scale";
        if ((against_opt && cmd != "against") || (a == "--grid" && cmd != "two-seed" && cmd != "against") ||
            ((a == "--pairs" || a == "--seed") && cmd != "tree-error"))
            throw Usage{a + " does not apply to " + cmd};
        if (a == "--ref-f-rms-t" && v >= 0) noise.f_rms_t = v;
        else if (a == "--ref-f-rms-r" && v >= 0) noise.f_rms_r = v;
        else if (a == "--ref-scale" && v > 0) noise.scale = v;
        else if (a == "--grid" && v >= 1 && v <= 12 && v == std::floor(v)) grid = int(v);
        else if (a == "--pairs" && v >= 1 && v == std::floor(v)) pairs = long(v);
        else if (a == "--seed" && v >= 0 && v == std::floor(v)) seed = std::uint64_t(v);
        else if (against_opt || a == "--grid" || a == "--pairs" || a == "--seed")
            throw Usage{"bad value '" + std::string(argv[i]) + "' for " + a};
        else throw Usage{"unknown option " + a};
    }
    if (noise.scale > 0 && (noise.f_rms_t >= 0 || noise.f_rms_r >= 0))
        throw Usage{"--ref-scale and --ref-f-rms-t/-r exclude each other"};
    const std::size_t want = cmd == "size" ? 1 : 2;
    if (cmd != "two-seed" && cmd != "against" && cmd != "tree-error" && cmd != "size")
        throw Usage{"unknown subcommand '" + cmd + "'"};
    if (files.size() != want) throw Usage{cmd + " takes " + std::to_string(want) + (want == 1 ? " file" : " files")};
    const BsdfDocument a = read_bsdf_document(files[0]);
    if (cmd == "size") {
        print(size_of(a), true);
        return 0;
    }
    const BsdfDocument b = read_bsdf_document(files[1]);
    if (cmd == "two-seed") print(two_seed(a, b, grid));
    else if (cmd == "against") print(against(a, b, noise, grid));
    else print(tree_error(a, b, pairs, seed, common_grid));
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const Usage& u) {
        if (!u.msg.empty()) std::fprintf(stderr, "noise_metrics: error: %s\n", u.msg.c_str());
        std::fprintf(stderr, "%s", kUsage);
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "noise_metrics: error: %s\n", e.what());
        return 1;
    }
}
