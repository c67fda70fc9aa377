#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <libgen/generate/checkpoint.h>
#include <libreduce/core/error.h>

#include "sampler_scenes.h"
#include "test_util.h"

using namespace bsdf;
using namespace testscenes;
namespace fs = std::filesystem;

namespace {

using TmpDir = testutil::TempDir;

Scene diffuser_scene(double rho = 0.8) {
    Scene scene;
    const auto m = scene.add_material(Material::trans("t", Rgb::grey(rho), 0.04, 0.05, 0.5, 0.3));
    add_quad(scene, {0, 0, 0}, {1, 0, -0.2}, {1, 1, -0.2}, {0, 1, 0}, m, m);
    return scene;
}

GenerateConfig both_sides() {
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.2, 0), 300);
    c.basis = BasisKind::tree4;
    c.log2_res = 2;
    c.forward = true;
    c.chroma = true;  // every optional array is saved too
    c.bin_variance = true;
    c.threads = 2;
    return c;
}

CheckpointKey key_of(const Scene& s, const std::string& command = "-t4 2 +f +b") {
    CheckpointKey k;
    k.command = command;
    k.geometry = scene_fingerprint(s);
    return k;
}

bool same(const GenerateResult& a, const GenerateResult& b) {
    auto eq = [](const std::vector<float>& x, const std::vector<float>& y) {
        return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
    };
    if (a.runs.size() != b.runs.size() || a.rays != b.rays) return false;
    for (std::size_t r = 0; r < a.runs.size(); ++r) {
        const RunTally &x = a.runs[r], &y = b.runs[r];
        if (!eq(x.trans, y.trans) || !eq(x.refl, y.refl) || !eq(x.trans_x, y.trans_x) || !eq(x.refl_z, y.refl_z) ||
            !eq(x.trans_var, y.trans_var) || !eq(x.refl_var, y.refl_var))
            return false;
        for (int b = 0; b < x.n_in; ++b)
            if (std::memcmp(&x.cells[b], &y.cells[b], sizeof(CellTally)) != 0) return false;
    }
    return true;
}

int cell_files(const fs::path& dir) {
    int n = 0;
    for (const char* run : {"backward", "forward"})
        if (fs::is_directory(dir / run))
            for (const auto& e : fs::directory_iterator(dir / run)) n += e.path().filename().string()[0] != '.';
    return n;
}

// A checkpoint in `dir` holding the given cells of both runs, as a killed run leaves it.
void save_cells(const fs::path& dir, const Scene& scene, GenerateConfig c, std::vector<int> cells) {
    Checkpoint ck(dir, key_of(scene), c);
    c.store = &ck;
    c.only_cells = std::move(cells);
    generate(scene, c);
}

std::string error_of(const fs::path& dir, const CheckpointKey& key, const GenerateConfig& c) {
    try {
        Checkpoint ck(dir, key, c);
    } catch (const InputError& e) {
        return e.what();
    }
    return {};
}

}  // namespace

TEST_CASE("checkpoint: every cell is saved; a resumed run gives the uninterrupted run's tallies") {
    const Scene scene = diffuser_scene();
    GenerateConfig c = both_sides();
    const GenerateResult plain = generate(scene, c);
    TmpDir tmp;
    const fs::path dir = tmp.path / "ck";
    {
        Checkpoint ck(dir, key_of(scene), c);
        CHECK(ck.resumed() == 0);
        CHECK(ck.total_cells() == 32);  // 16 incident cells, two runs
        c.store = &ck;
        CHECK(same(generate(scene, c), plain));
    }
    CHECK(cell_files(dir) == 32);
    // As after a kill: some cells missing, one temporary file left over.
    fs::remove(dir / "backward" / "cell-000003");
    fs::remove(dir / "forward" / "cell-000000");
    fs::remove(dir / "forward" / "cell-000015");
    std::ofstream(dir / "forward" / ".cell-000007.Ab12Cd") << "partial";
    {
        Checkpoint ck(dir, key_of(scene), c);
        CHECK(ck.resumed() == 29);
        CHECK_FALSE(fs::exists(dir / "forward" / ".cell-000007.Ab12Cd"));
        std::atomic<std::uint64_t> progress{0};
        c.store = &ck;
        c.progress = &progress;
        c.threads = 1;
        CHECK(same(generate(scene, c), plain));
        CHECK(progress.load() == 32 * plain.photons_per_cell);  // resumed cells count as done
        CHECK(cell_files(dir) == 32);
    }
}

TEST_CASE("checkpoint: another command, geometry, format or layout is refused, naming which") {
    const Scene scene = diffuser_scene();
    GenerateConfig c = both_sides();
    TmpDir tmp;
    const fs::path dir = tmp.path / "ck";
    save_cells(dir, scene, c, {0, 1});
    CHECK(error_of(dir, key_of(scene, "-t4 2 +f +b -c 500"), c).find("made by another command") != std::string::npos);
    CHECK(error_of(dir, key_of(diffuser_scene(0.7)), c).find("made from other geometry") != std::string::npos);
    CheckpointKey other = key_of(scene);
    other.format = "fastbsdf-checkpoint 0";
    CHECK(error_of(dir, other, c).find("written by another build format") != std::string::npos);
    GenerateConfig fewer = c;
    fewer.chroma = false;
    CHECK(error_of(dir, key_of(scene), fewer).find("tally layout") != std::string::npos);
    CHECK(error_of(dir, key_of(scene), c).empty());  // the original still opens
}

TEST_CASE("checkpoint: damaged files and wrong paths are refused, never reused") {
    const Scene scene = diffuser_scene();
    GenerateConfig c = both_sides();
    TmpDir tmp;
    const fs::path dir = tmp.path / "ck";
    save_cells(dir, scene, c, {2, 5});
    const fs::path cell = dir / "backward" / "cell-000005";
    REQUIRE(fs::exists(cell));
    const auto size = fs::file_size(cell);
    std::string bytes;
    {
        std::ifstream f(cell, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    }
    SUBCASE("a truncated cell") {
        fs::resize_file(cell, size - 9);
        CHECK(error_of(dir, key_of(scene), c).find("cell-000005: truncated") != std::string::npos);
    }
    SUBCASE("one flipped byte in a cell, anywhere") {
        for (std::size_t at : {std::size_t(3), std::size_t(30), std::size_t(size / 2), std::size_t(size - 1)}) {
            std::string b = bytes;
            b[at] = char(b[at] ^ 0x10);
            std::ofstream(cell, std::ios::binary | std::ios::trunc) << b;
            CHECK(error_of(dir, key_of(scene), c).find("cell-000005: damaged") != std::string::npos);
        }
    }
    SUBCASE("a flipped byte in the manifest") {
        std::fstream f(dir / "manifest", std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(40);
        f.put('#');
        f.close();
        CHECK(error_of(dir, key_of(scene), c).find("manifest: damaged") != std::string::npos);
    }
    SUBCASE("a stray file in a run folder") {
        std::ofstream(dir / "forward" / "notes.txt") << "x";
        CHECK(error_of(dir, key_of(scene), c).find("unexpected file") != std::string::npos);
    }
    SUBCASE("DIR is a file; DIR is a folder of something else") {
        const fs::path file = tmp.path / "plain";
        std::ofstream(file) << "not a folder";
        CHECK(error_of(file, key_of(scene), c).find("exists and is not a directory") != std::string::npos);
        const fs::path other = tmp.path / "other";
        fs::create_directory(other);
        std::ofstream(other / "photo.png") << "x";
        CHECK(error_of(other, key_of(scene), c).find("not a genbsdf checkpoint") != std::string::npos);
    }
}

TEST_CASE("checkpoint: the scene fingerprint sees geometry and materials") {
    const Scene a = diffuser_scene();
    CHECK(scene_fingerprint(a) == scene_fingerprint(diffuser_scene()));
    CHECK(scene_fingerprint(a) != scene_fingerprint(diffuser_scene(0.81)));
    Scene moved = diffuser_scene();
    moved.vertices[1].z += 1e-12;
    CHECK(scene_fingerprint(a) != scene_fingerprint(moved));
}
