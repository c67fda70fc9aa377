#include <libgen/generate/bsdf_output.h>

#include <algorithm>
#include <cstdio>

#include <libgen/generate/error_estimate.h>
#include <libreduce/core/error.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/xml/bsdf_document.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/zero_fill.h>
#include <libreduce/xml/xml_writer.h>

namespace bsdf {

namespace {

const std::vector<float>& channel_of(const RunTally& run, bool transmission, char channel) {
    switch (channel) {
    case 'X': return transmission ? run.trans_x : run.refl_x;
    case 'Z': return transmission ? run.trans_z : run.refl_z;
    default: return transmission ? run.trans : run.refl;
    }
}

BlockDirection direction_of(RunSide side, bool transmission) {
    // genbsdf.md §10.1 with the WINDOW 6 names (xml-format.md §5.1): light from the
    // room side (backward) is "Back".
    if (side == RunSide::backward)
        return transmission ? BlockDirection::TransmissionBack : BlockDirection::ReflectionBack;
    return transmission ? BlockDirection::TransmissionFront : BlockDirection::ReflectionFront;
}

std::string fmt_15g(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.15g", v);  // Perl's default number formatting
    return buf;
}

// §10.1: one anisotropic transmission tree suffices (reciprocity): TT4 leaves out
// the forward transmission when the backward run exists.
bool written(const GenerateResult& result, const RunTally& run, bool transmission) {
    return !(result.basis.kind() == BasisKind::tree4 && transmission && run.side == RunSide::forward &&
             result.run(RunSide::backward) != nullptr);
}

// +a averages a tree block with its reciprocal: rank 3 always, rank 4 reflection
// only (TT4 transmission is one tree for both directions, §10.1).
bool averaged_block(const GenerateResult& result, const PackageConfig& config, bool transmission) {
    return config.reciprocity_average && (result.basis.kind() == BasisKind::tree3 || !transmission);
}

// The tree of one block and channel as written: the percentile rule, the full grid
// (p < 0) or the noise-aware rule; u and v follow the Y tree `shape` under it.
TensorTree reduce_block(const GenerateResult& result, const RunTally& run, bool transmission, char ch,
                        const PackageConfig& config, const TensorTree* shape) {
    const int rank = result.basis.kind() == BasisKind::tree3 ? 3 : 4;
    const bool average = averaged_block(result, config, transmission);
    if (config.percentile < 0) return TensorTree::from_grid(tally_grid(result, run, transmission, ch));
    if (config.noise_reduce && shape) return reduce_like(tally_grid(result, run, transmission, ch), *shape);
    if (config.noise_reduce) {
        // Views of the tallies, unscaled (no copy of a fine grid): the rule's
        // decisions do not change when values scale by s and variances by s^2,
        // so the tree's values are scaled afterwards.
        const std::vector<float>& val = transmission ? run.trans : run.refl;
        const std::vector<float>& var = transmission ? run.trans_var : run.refl_var;
        const Grid vg = Grid::view(rank, result.basis.log2_res(), val.data());
        if (var.size() != vg.size()) throw UsageError("--reduce noise needs the bins' variances");
        const Grid sg = Grid::view(rank, result.basis.log2_res(), var.data());
        NoiseReduceConfig nc;
        nc.tolerance = config.noise_tolerance;
        nc.reciprocity_average = average;
        nc.threads = config.threads;
        nc.empty_floor = true;  // a bin no photon reached is undersampled, not 0
        nc.fill_unreached = !transmission && result.diffuse;
        TensorTree t = reduce_noise_aware(vg, sg, nc).tree;
        const double n = result.basis.res();
        const float scale = float(n * n / kPi);
        for (float& x : t.values()) x *= scale;
        return t;
    }
    Grid g = tally_grid(result, run, transmission, ch);
    ReduceConfig rc;
    rc.percentile = ch == 'Y' ? config.percentile : 100 - (100 - config.percentile) * 0.25;
    rc.reciprocity_average = average;
    rc.threads = config.threads;
    // Reflection of a diffusing scene: no leaf of 0 over bins nothing reached
    // (zero_fill.h), as the noise rule's fill_unreached; transmission keeps the
    // zeros of blocked directions, a mirror or a pane its true zeros.
    if (!transmission && result.diffuse) return fill_zero_leaves(TensorTree::build(g, rc)).tree;
    return TensorTree::build(g, rc);
}

// The blocks of one run set labelled as band `band` (Visible: with its CIE blocks).
void add_blocks(BsdfDocument& doc, const GenerateResult& result, const PackageConfig& config, Spectrum band,
                const std::vector<TensorTree>* y_trees) {
    const BasisKind kind = result.basis.kind();
    std::size_t block = 0;  // index of the written block (y_trees)
    const bool colour = band == Spectrum::Visible && !result.runs.empty() && result.runs.front().has_colour();
    for (const RunTally& run : result.runs) {
        for (bool transmission : {true, false}) {
            if (!written(result, run, transmission)) continue;
            const BlockDirection dir = direction_of(run.side, transmission);
            auto add = [&](Spectrum s, auto data) {
                DataBlock b;
                b.direction = dir;
                b.spectrum = s;
                b.wavelength = std::string(spectrum_keyword(s));
                if (s == Spectrum::Solar) {
                    // WINDOW's labels of a Solar block (LBNL's CGDB files; issue 25),
                    // where wrapBSDF writes D65 and no detector.
                    b.source_spectrum = "ASTM 891 direct 1.5 atmosphere";
                    b.detector_spectrum = "Flat";
                }
                b.data = std::move(data);
                doc.blocks.push_back(std::move(b));
            };
            if (kind == BasisKind::klems) {
                const KlemsBasis& kb = result.basis.klems_basis();
                for (char ch : colour ? std::string("YXZ") : std::string("Y")) {
                    KlemsMatrix m{kb, kb, tally_matrix(result, run, transmission, ch)};
                    add(ch == 'Y' ? band : ch == 'X' ? Spectrum::CieX : Spectrum::CieZ, std::move(m));
                }
            } else {
                TensorTree y;
                const bool kept = y_trees && block < y_trees->size();
                for (char ch : colour ? std::string("Yuv") : std::string("Y")) {
                    TensorTree t = ch == 'Y' && kept ? (*y_trees)[block]
                                                     : reduce_block(result, run, transmission, ch, config,
                                                                    ch == 'Y' ? nullptr : &y);
                    if (ch == 'Y') y = t;
                    add(ch == 'Y' ? band : ch == 'u' ? Spectrum::CieU : Spectrum::CieV, std::move(t));
                }
            }
            ++block;
        }
    }
}

// WINDOW's order (the WinCalc files): Solar, Visible (with its CIE blocks), NIR;
// then Transmission Front, Transmission Back, Reflection Front, Reflection Back.
int band_rank(Spectrum s) {
    switch (s) {
    case Spectrum::Solar: return 0;
    case Spectrum::NIR: return 2;
    default: return 1;
    }
}
int direction_rank(BlockDirection d) {
    switch (d) {
    case BlockDirection::TransmissionFront: return 0;
    case BlockDirection::TransmissionBack: return 1;
    case BlockDirection::ReflectionFront: return 2;
    default: return 3;
    }
}

BsdfDocument make_document(const std::vector<BandResult>& bands, bool window_order, const PackageConfig& config,
                           WriteConfig& wc) {
    if (bands.empty()) throw UsageError("no band to write");
    BsdfDocument doc;
    const BasisKind kind = bands.front().result->basis.kind();
    doc.structure = kind == BasisKind::klems   ? DataStructure::Columns
                    : kind == BasisKind::tree3 ? DataStructure::TensorTree3
                                               : DataStructure::TensorTree4;
    if (config.embed_geometry && !config.mgf.empty()) doc.geometry = Geometry{config.mgf, config.unit};
    for (const BandResult& b : bands) {
        if (b.result->basis.kind() != kind || b.result->basis.incident_count() != bands.front().result->basis.incident_count())
            throw UsageError("the bands of one file must share one basis");
        add_blocks(doc, *b.result, config, b.spectrum, b.y_trees);
    }
    if (window_order)
        std::stable_sort(doc.blocks.begin(), doc.blocks.end(), [](const DataBlock& a, const DataBlock& b) {
            const int ba = band_rank(a.spectrum), bb = band_rank(b.spectrum);
            if (ba != bb) return ba < bb;
            return direction_rank(a.direction) < direction_rank(b.direction);
        });

    // wrapBSDF's command line (§12): -f per -s, -W, -u unit, then t/w/h (later wins).
    wc.window6 = config.window6;
    wc.unit = config.unit;
    for (const std::string& s : config.field_specs)
        for (auto& f : parse_field_assignments(s)) wc.fields.push_back(std::move(f));
    for (const auto& f : config.extra_fields) wc.fields.push_back(f);
    wc.fields.emplace_back("t", fmt_15g(config.thickness));
    wc.fields.emplace_back("w", fmt_15g(config.width));
    wc.fields.emplace_back("h", fmt_15g(config.height));
    wc.comments = config.comments;
    // Noise-rule trees (not Radiance's reducer output, so not held to its layout)
    // are written compactly: about 40 % of the bytes for a fine tree.
    wc.compact_trees = config.noise_reduce && config.percentile >= 0;
    return doc;
}

}  // namespace

Grid tally_grid(const GenerateResult& result, const RunTally& run, bool transmission, char channel) {
    const int rank = result.basis.kind() == BasisKind::tree3 ? 3 : 4;
    Grid g(rank, result.basis.log2_res());
    const double n = result.basis.res();
    const double scale = n * n / kPi;  // 1 / projected solid angle of a cell (§9)
    const std::vector<float>& Y = channel_of(run, transmission, 'Y');
    // Grid order (incident cell slowest, exiting ox*N + oy fastest) is the tally order.
    float* out = g.data();
    if (channel == 'Y') {
        for (std::size_t i = 0; i < g.size(); ++i) out[i] = float(Y[i] * scale);
        return g;
    }
    const std::vector<float>& X = channel_of(run, transmission, 'X');
    const std::vector<float>& Z = channel_of(run, transmission, 'Z');
    for (std::size_t i = 0; i < g.size(); ++i) {
        const double y = Y[i], den = X[i] + 15 * y + 3 * Z[i];
        if (channel == 'u')
            out[i] = float(y > 0 && den > 0 ? 4 * X[i] / den : 4.0 / 19);
        else
            out[i] = float(y > 0 && den > 0 ? 9 * y / den : 9.0 / 19);
    }
    return g;
}

std::vector<double> tally_matrix(const GenerateResult& result, const RunTally& run, bool transmission,
                                 char channel) {
    const std::vector<float>& F = channel_of(run, transmission, channel);
    const int n_in = run.n_in, n_out = run.n_out;
    std::vector<double> m(std::size_t(n_in) * n_out);
    for (int j = 0; j < n_out; ++j) {
        const double inv = 1.0 / result.basis.exit_lambda(j);
        for (int b = 0; b < n_in; ++b) m[std::size_t(j) * n_in + b] = F[run.index(b, j)] * inv;
    }
    return m;
}

namespace {

std::vector<std::string> write_document(const BsdfDocument& doc, const WriteConfig& wc, const std::string& path) {
    if (!path.empty()) return write_bsdf_document_file(path, doc, wc);
    std::vector<std::string> w = write_bsdf_document(stdout, doc, wc);
    std::fflush(stdout);
    return w;
}

}  // namespace

std::vector<BlockError> block_errors(const GenerateResult& result, const PackageConfig& config,
                                     std::vector<TensorTree>* y_trees) {
    std::vector<BlockError> out;
    if (y_trees) y_trees->clear();
    for (const RunTally& run : result.runs)
        for (bool transmission : {true, false}) {
            if (!written(result, run, transmission)) continue;
            BlockError e = grid_block_error(run, transmission);
            if (result.basis.kind() != BasisKind::klems && config.percentile >= 0) {
                TensorTree t = reduce_block(result, run, transmission, 'Y', config, nullptr);
                set_leaf_errors(e, run, t, result.basis.log2_res(), averaged_block(result, config, transmission));
                const TreeFloor f = tree_floor(t);
                e.lambertian = kPi * f.least;
                e.zero_leaves = f.zeros;
                if (y_trees) y_trees->push_back(std::move(t));
            }
            out.push_back(std::move(e));
        }
    return out;
}

std::vector<std::string> write_bsdf_xml(const GenerateResult& result, const PackageConfig& config,
                                        const std::string& path, const std::vector<TensorTree>* y_trees) {
    WriteConfig wc;
    const BsdfDocument doc = make_document({{Spectrum::Visible, &result, y_trees}}, false, config, wc);
    return write_document(doc, wc, path);
}

std::string bsdf_xml_string(const GenerateResult& result, const PackageConfig& config,
                            const std::vector<TensorTree>* y_trees) {
    WriteConfig wc;
    const BsdfDocument doc = make_document({{Spectrum::Visible, &result, y_trees}}, false, config, wc);
    return bsdf_document_to_string(doc, wc);
}

std::vector<std::string> write_bsdf_xml(const std::vector<BandResult>& bands, const PackageConfig& config,
                                        const std::string& path) {
    WriteConfig wc;
    const BsdfDocument doc = make_document(bands, true, config, wc);
    return write_document(doc, wc, path);
}

std::string bsdf_xml_string(const std::vector<BandResult>& bands, const PackageConfig& config) {
    WriteConfig wc;
    const BsdfDocument doc = make_document(bands, true, config, wc);
    return bsdf_document_to_string(doc, wc);
}

}  // namespace bsdf
