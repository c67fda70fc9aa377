// generate() over ranks (ranks.h), with threads as ranks (thread_links): the same
// tallies, byte for byte, as one process, for Klems and trees, whole cells and
// cells cut into batch ranges, target rounds and checkpoints; a rank that traces
// another scene is refused.
#include <doctest/doctest.h>

#include <cstring>
#include <exception>
#include <filesystem>
#include <thread>

#include <libgen/generate/checkpoint.h>
#include <libgen/generate/generator.h>
#include <libgen/generate/ranks.h>
#include <libreduce/core/error.h>

#include "../sampler_scenes.h"

using namespace bsdf;
using namespace testscenes;

namespace {

bool same(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

void check_same(const GenerateResult& a, const GenerateResult& b) {
    REQUIRE(a.runs.size() == b.runs.size());
    CHECK(a.photons == b.photons);
    CHECK(a.rays == b.rays);
    CHECK(a.target.rounds == b.target.rounds);
    for (std::size_t r = 0; r < a.runs.size(); ++r) {
        const RunTally &x = a.runs[r], &y = b.runs[r];
        CHECK(same(x.trans, y.trans));
        CHECK(same(x.refl, y.refl));
        CHECK(same(x.trans_var, y.trans_var));
        CHECK(same(x.refl_var, y.refl_var));
        CHECK(same(x.trans_x, y.trans_x));
        REQUIRE(x.cells.size() == y.cells.size());
        for (std::size_t c = 0; c < x.cells.size(); ++c) {
            CHECK(x.cells[c].photons == y.cells[c].photons);
            CHECK(std::memcmp(&x.cells[c].account, &y.cells[c].account, sizeof(EnergyAccount)) == 0);
            CHECK(x.cells[c].dh_t_rep == y.cells[c].dh_t_rep);
            CHECK(x.cells[c].transmitted_error == y.cells[c].transmitted_error);
        }
    }
}

// generate() on `n` thread-ranks of `threads` threads each; rank k traces
// scenes[k] (scenes[0] for all when there is one). Rank 0's result; the other
// ranks' must hold no runs.
GenerateResult over_ranks(const std::vector<const Scene*>& scenes, GenerateConfig c, int n, int threads) {
    auto links = thread_links(n);
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
    std::vector<int> runs(static_cast<std::size_t>(n), 0);
    std::vector<std::thread> others;
    for (int k = 1; k < n; ++k)
        others.emplace_back([&, k] {
            GenerateConfig ck = c;
            ck.ranks = links[std::size_t(k)].get();
            ck.threads = threads;
            ck.on_round = nullptr;
            ck.store = nullptr;
            ck.progress = nullptr;
            try {
                runs[std::size_t(k)] = int(generate(*scenes[scenes.size() > 1 ? std::size_t(k) : 0], ck).runs.size());
            } catch (...) {
                errors[std::size_t(k)] = std::current_exception();
            }
        });
    c.ranks = links[0].get();
    c.threads = threads;
    GenerateResult r;
    try {
        r = generate(*scenes[0], c);
    } catch (...) {
        errors[0] = std::current_exception();
    }
    for (std::thread& t : others) t.join();
    for (int k = 1; k < n; ++k) CHECK(runs[std::size_t(k)] == 0);
    if (errors[0]) std::rethrow_exception(errors[0]);
    for (int k = 1; k < n; ++k)
        if (errors[std::size_t(k)]) std::rethrow_exception(errors[std::size_t(k)]);
    return r;
}

Scene trans_sheet() {
    Scene scene;
    const auto m = scene.add_material(Material::trans("t", Rgb(0.8, 0.6, 0.5), 0.04, 0.05, 0.5, 0.3));
    add_quad(scene, {0, 0, 0}, {1, 0, -0.2}, {1, 1, -0.2}, {0, 1, 0}, m, m);
    return scene;
}

// Klems quarter, the sheet's box, one thread.
GenerateConfig quarter(std::uint64_t samples) {
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.2, 0), samples);
    c.klems = KlemsKind::Quarter;
    c.threads = 1;
    return c;
}

}  // namespace

TEST_CASE("ranks: Klems over 1, 2 and 3 ranks gives one process's bytes") {
    const Scene scene = trans_sheet();  // coloured: RGB transport
    GenerateConfig c = quarter(5000);  // 3 batches per cell
    c.forward = true;
    const GenerateResult one = generate(scene, c);
    for (int n : {1, 2, 3}) {
        CAPTURE(n);
        const GenerateResult r = over_ranks({&scene}, c, n, 1 + n % 2);
        check_same(one, r);
        REQUIRE(r.ranks.size() == std::size_t(n));
        std::uint64_t photons = 0;
        for (const RankFigures& f : r.ranks) photons += f.photons;
        CHECK(photons == one.photons);
        if (n > 1) CHECK(r.ranks[1].photons > 0);
    }
}

TEST_CASE("ranks: cells cut into batch ranges are folded in batch order") {
    const Scene scene = trans_sheet();
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.2, 0), 40000);  // 20 batches per cell
    c.only_cells = {0, 7};  // few cells, many batches: each is cut over the lanes
    c.threads = 1;
    const GenerateResult one = generate(scene, c);
    const GenerateResult r = over_ranks({&scene}, c, 3, 2);
    check_same(one, r);
    // Two whole cells could keep at most two ranks busy: every rank traced, so
    // the cells were cut.
    REQUIRE(r.ranks.size() == 3);
    for (const RankFigures& f : r.ranks) CHECK(f.photons > 0);
}

TEST_CASE("ranks: a tree with coverage splits, and a target run, give one process's bytes") {
    const Scene scene = trans_sheet();
    GenerateConfig c = klems_config(box(0, 1, 0, 1, -0.2, 0), 300);
    c.basis = BasisKind::tree4;
    c.log2_res = 3;
    c.coverage = true;
    c.threads = 2;
    check_same(generate(scene, c), over_ranks({&scene}, c, 2, 1));

    GenerateConfig t = quarter(100);
    t.target_error = 0.03;
    const GenerateResult one = generate(scene, t);
    CHECK(one.target.rounds >= 2);
    check_same(one, over_ranks({&scene}, t, 3, 1));
}

TEST_CASE("ranks: a checkpoint on rank 0 resumes a run over ranks") {
    const Scene scene = trans_sheet();
    GenerateConfig c = quarter(500);
    const GenerateResult one = generate(scene, c);
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "fastbsdf-ranks-checkpoint";
    std::filesystem::remove_all(dir);
    CheckpointKey key;
    key.command = "ranks test";
    {
        GenerateConfig part = c;  // half the cells, as a killed run leaves them
        for (int b = 0; b < make_basis(c).incident_count(); b += 2) part.only_cells.push_back(b);
        Checkpoint cp(dir, key, part);
        part.store = &cp;
        (void)over_ranks({&scene}, part, 2, 1);
    }
    Checkpoint cp(dir, key, c);
    CHECK(cp.resumed() == std::size_t((make_basis(c).incident_count() + 1) / 2));
    c.store = &cp;
    const GenerateResult r = over_ranks({&scene}, c, 3, 1);
    check_same(one, r);
    std::uint64_t traced = 0;
    for (const RankFigures& f : r.ranks) traced += f.photons;
    CHECK(traced < one.photons);  // the resumed cells were not traced again
    std::filesystem::remove_all(dir);
}

TEST_CASE("ranks: a rank that traces another scene is refused") {
    const Scene scene = trans_sheet();
    Scene other = trans_sheet();
    other.materials[0] = Material::trans("t", Rgb(0.7, 0.6, 0.5), 0.04, 0.05, 0.5, 0.3);
    GenerateConfig c = quarter(200);
    try {
        (void)over_ranks({&scene, &other}, c, 2, 1);
        FAIL("no error");
    } catch (const UsageError& e) {
        CHECK(std::string(e.what()).find("rank 1 (") == 0);
        CHECK(std::string(e.what()).find("traces another scene") != std::string::npos);
    }
}
