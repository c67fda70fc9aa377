// The fuzz targets (fuzz_targets.h).
#include "fuzz_targets.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <unistd.h>

#include <libgen/io/mgf_reader.h>
#include <libgen/io/mgf_writer.h>
#include <libgen/io/obj_reader.h>
#include <libgen/io/radiance_reader.h>
#include <libreduce/bsdf/bsdf.h>
#include <libreduce/core/error.h>
#include <libreduce/tree/grid.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>

namespace fuzzing {

namespace {

// An empty private folder per process: MGF includes and Radiance paths resolve
// against it (so they find nothing), and the OBJ target writes its two files there.
const std::filesystem::path& scratch() {
    static const std::filesystem::path dir = [] {
        std::string tmpl = (std::filesystem::temp_directory_path() / "fastbsdf-fuzz-XXXXXX").string();
        if (!::mkdtemp(tmpl.data())) std::abort();
        return std::filesystem::path(tmpl);
    }();
    return dir;
}

std::string text_of(const std::uint8_t* data, std::size_t size) {
    return std::string(reinterpret_cast<const char*>(data), size);
}

// Handled input: read, or refused the way the tools refuse input.
template <class F>
int guarded(F&& f) {
    try {
        f();
    } catch (const bsdf::InputError&) {
    } catch (const bsdf::UsageError&) {
    }
    return 0;
}

bsdf::ReadOptions untrusted() {
    bsdf::ReadOptions o;
    o.allow_commands = false;
    // A scene of this many faces takes a second under the sanitizers; more only
    // repeats the same code (nested xf arrays reach any count in a few lines).
    o.max_faces = 20000;
    return o;
}

// A scene that was read is also measured and written back as MGF (what genbsdf
// does with it before tracing).
void use(const bsdf::Scene& scene) {
    (void)scene.bounds();
    (void)bsdf::mgf_string(scene);
}

void write(const std::filesystem::path& p, std::string_view text) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(text.data(), std::streamsize(text.size()));
    if (!f) std::abort();
}

}  // namespace

int fuzz_mgf(const std::uint8_t* data, std::size_t size) {
    return guarded([&] { use(bsdf::read_mgf_string(text_of(data, size), "fuzz.mgf", untrusted(), scratch())); });
}

int fuzz_radiance(const std::uint8_t* data, std::size_t size) {
    return guarded(
        [&] { use(bsdf::read_radiance_string(text_of(data, size), "fuzz.rad", untrusted(), scratch())); });
}

int fuzz_obj(const std::uint8_t* data, std::size_t size) {
    const std::string text = text_of(data, size);
    static constexpr std::string_view kSep = "\n#@MTL\n";
    const std::size_t cut = text.find(kSep);
    const std::filesystem::path obj = scratch() / "in.obj", mtl = scratch() / "in.mtl";
    write(obj, std::string_view(text).substr(0, cut));
    if (cut != std::string::npos) write(mtl, std::string_view(text).substr(cut + kSep.size()));
    else std::filesystem::remove(mtl);
    return guarded([&] { use(bsdf::read_obj(obj, untrusted())); });
}

int fuzz_xml(const std::uint8_t* data, std::size_t size) {
    return guarded([&] {
        const bsdf::BsdfDocument doc = bsdf::parse_bsdf_document(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.xml");
        for (bsdf::Spectrum s : {bsdf::Spectrum::Visible, bsdf::Spectrum::Solar}) {
            const bsdf::Bsdf f(doc, s);
            const bsdf::Vec3 dirs[] = {{0, 0, 1}, {0.5, 0.3, 0.81240384}, {-0.6, 0.1, -0.79372539}, {0, 0, -1},
                                       {0.99, 0, 0.14106736}};
            for (const bsdf::Vec3& in : dirs) {
                (void)f.direct_hemi(in);
                (void)f.direct_hemi(in, bsdf::kSampleR | bsdf::kSampleS);
                (void)f.resolution(in);
                for (const bsdf::Vec3& out : dirs) {
                    (void)f.eval(in, out);
                    (void)f.eval_radiance(in, out);
                    (void)f.resolution(in, out);
                    if (f.has_colour()) (void)f.eval_xyz(in, out);
                }
                for (double r : {0.1, 0.6, 0.97}) {
                    const bsdf::BsdfSample smp = f.sample(in, r, {r * 0.7, 1 - r});
                    if (!(smp.weight >= 0)) std::abort();  // NaN or negative albedo
                }
            }
            for (int d = 0; d < 4; ++d)
                if (f.has_block(bsdf::BlockDirection(d))) (void)f.hemi_hemi(bsdf::BlockDirection(d));
        }
    });
}

int fuzz_grid(const std::uint8_t* data, std::size_t size) {
    // Byte 0: format (a/f/d by bits 0-1), rank (bit 2: 3 or 4), -a (bit 3),
    // lenient (bit 4); byte 1: log2 size 1..4 and the percentile; then the values.
    if (size < 2) return 0;
    const int fmt = data[0] & 3;
    const bsdf::GridFormat format = fmt == 1 ? bsdf::GridFormat::Float
                                    : fmt == 2 ? bsdf::GridFormat::Double
                                               : bsdf::GridFormat::Ascii;
    const int rank = data[0] & 4 ? 3 : 4;
    const int log2 = 1 + (data[1] & 3);
    bsdf::ReduceConfig rc;
    rc.reciprocity_average = data[0] & 8;
    rc.percentile = (data[1] >> 2) * (99.9 / 63.0);
    rc.threads = 1;
    bsdf::GridReadOptions ro;
    ro.threads = 1;
    ro.strict = !(data[0] & 16);
    // fmemopen refuses an empty buffer: the empty input is /dev/null.
    std::FILE* in = size > 2 ? ::fmemopen(const_cast<std::uint8_t*>(data + 2), size - 2, "rb")
                             : std::fopen("/dev/null", "rb");
    if (!in) std::abort();
    const int r = guarded([&] {
        bsdf::Grid grid(rank, log2);
        bsdf::read_grid(in, "fuzz.grid", format, grid, ro);
        bsdf::TensorTree tree = bsdf::TensorTree::build(grid, rc);
        const std::string text = bsdf::encode_tree(tree);
        // The text rttree_reduce prints must read back as the same tree (values
        // to the precision printed: "%.3e" below 0.001 and from 10, tree-text.h).
        const bsdf::TensorTree back = bsdf::decode_tree(text, rank);
        if (back.nodes() != tree.nodes() || back.values().size() != tree.values().size()) std::abort();
        for (std::size_t i = 0; i < back.values().size(); ++i) {
            const double a = tree.values()[i], b = back.values()[i];
            if (std::fabs(a - b) > 5.01e-4 * std::fabs(a) + 6e-8) std::abort();  // "%.3e" at worst
        }
    });
    std::fclose(in);
    return r;
}

const std::vector<NamedTarget>& targets() {
    static const std::vector<NamedTarget> all = {
        {"mgf", fuzz_mgf}, {"radiance", fuzz_radiance}, {"obj", fuzz_obj}, {"xml", fuzz_xml}, {"grid", fuzz_grid}};
    return all;
}

}  // namespace fuzzing
