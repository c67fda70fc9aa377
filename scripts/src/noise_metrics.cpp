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
#include <random>
#include <string>
#include <vector>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

#include "noise_metrics_core.h"

namespace {

using namespace bsdf;
using namespace noise_metrics;

struct Usage {
    std::string msg;
};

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
