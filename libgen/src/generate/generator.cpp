#include <libgen/generate/generator.h>

#include "cell_tracer.h"
#include "distributed.h"
#include "round_plan.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include <sched.h>
#include <unistd.h>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <libgen/generate/error_estimate.h>
#include <libgen/trace/embree_scene.h>
#include <libgen/scene/scene.h>
#include <libreduce/core/error.h>

namespace bsdf {

// Plan, CellTracer and the round planning (cell_tracer.h, round_plan.h).
using namespace detail;

namespace {

// Grey when every material a triangle uses, on either side, is grey (defined but
// unused materials do not count).
bool scene_is_grey(const Scene& scene) {
    std::vector<char> used(scene.materials.size(), 0);
    for (const Triangle& t : scene.triangles) used[t.material[0]] = used[t.material[1]] = 1;
    for (std::size_t k = 0; k < used.size(); ++k)
        if (used[k] && !scene.materials[k].is_grey()) return false;
    return true;
}

// Whether a material a triangle uses scatters part of the light Lambertianly
// (GenerateResult::diffuse; Material::diffuses).
bool scene_is_diffuse(const Scene& scene) {
    std::vector<char> used(scene.materials.size(), 0);
    for (const Triangle& t : scene.triangles) used[t.material[0]] = used[t.material[1]] = 1;
    for (std::size_t k = 0; k < used.size(); ++k) {
        if (!used[k]) continue;
        if (scene.materials[k].diffuses()) return true;
    }
    return false;
}

int usable_cores() {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
    return int(std::max(1u, std::thread::hardware_concurrency()));
}

std::uint64_t physical_memory() {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : 0;
}

// n rounded up to whole multiples of the replicates, so that each gets its share.
std::uint64_t whole_replicates(std::uint64_t n) {
    const auto M = std::uint64_t(kReplicates);
    return (n + M - 1) / M * M;
}

// Tensor-tree resolutions 2^1 .. 2^12 per axis (2^12: 2.8e14 cells, beyond any
// machine's memory; the memory check refuses what does not fit).
void check_resolution(const GenerateConfig& c) {
    if (c.basis != BasisKind::klems && (c.log2_res < 1 || c.log2_res > 12))
        throw UsageError("tensor-tree resolution 2^" + std::to_string(c.log2_res) + " is out of range (1..12)");
}

}  // namespace

void aperture_strata(std::uint64_t samples, double width, double height, std::uint64_t& nx, std::uint64_t& ny) {
    nx = std::uint64_t(std::sqrt(double(samples) * width / height) + 1);
    ny = std::uint64_t(double(samples) / double(nx) + 1);
}

IncidentBasis make_basis(const GenerateConfig& c) {
    switch (c.basis) {
    case BasisKind::klems: return IncidentBasis::klems(c.klems);
    case BasisKind::tree4: return IncidentBasis::tree4(c.log2_res);
    case BasisKind::tree3: return IncidentBasis::tree3(c.log2_res);
    }
    return IncidentBasis::klems(c.klems);
}

int tally_arrays(const GenerateConfig& c) { return Slots(c.chroma, c.bin_variance).arrays; }

std::uint64_t tally_bytes(const GenerateConfig& c) {
    check_resolution(c);
    const IncidentBasis b = make_basis(c);
    const std::uint64_t cells = std::uint64_t(b.incident_count()) * std::uint64_t(b.exiting_count());
    const std::uint64_t runs = std::uint64_t(int(c.backward) + int(c.forward));
    return runs * std::uint64_t(tally_arrays(c)) * cells * sizeof(float);
}

RunSummary GenerateResult::summary(const RunTally& run) const {
    RunSummary s;
    double wsum = 0, vt = 0, vr = 0;
    double worst = -1;
    for (int b = 0; b < run.n_in; ++b) {
        const double w = basis.incident_weight(b);
        const CellTally& c = run.cells[b];
        s.hemi_t += w * c.account.transmitted;
        s.hemi_r += w * c.account.reflected;
        vt += w * w * c.transmitted_error * c.transmitted_error;
        vr += w * w * c.reflected_error * c.reflected_error;
        wsum += w;
        const double dev = std::fabs(c.account.sum() - 1);
        if (dev > worst) { worst = dev; s.worst = c.account; }
    }
    if (wsum > 0) {
        s.hemi_t /= wsum;
        s.hemi_r /= wsum;
        s.hemi_t_error = std::sqrt(vt) / wsum;
        s.hemi_r_error = std::sqrt(vr) / wsum;
    }
    const std::vector<int> nc = basis.normal_cells();
    for (int b : nc) {
        s.normal_t += run.cells[b].account.transmitted / nc.size();
        s.normal_r += run.cells[b].account.reflected / nc.size();
    }
    return s;
}

namespace {

// Step 1, the plan (Plan, cell_tracer.h).
Plan plan_runs(const Scene& scene, const GenerateConfig& config) {
    if (!config.backward && !config.forward) throw UsageError("Must have at least one of +forward or +backward");
    const Bounds& box = config.box;
    Plan p;
    p.width = box.hi.x - box.lo.x;
    p.height = box.hi.y - box.lo.y;
    if (!(p.width > 0) || !(p.height > 0))
        throw UsageError("the aperture (x and y extent of the bounding box) has no area");
    if (config.samples < 1) throw UsageError("-c needs at least one sample");
    if (config.samples > 1000000000) throw UsageError("-c is limited to 10^9 photons per incident direction");
    if (std::isnan(config.target_error) || config.target_error < 0 || std::isinf(config.target_error))
        throw UsageError("the target error must be a positive number");
    if (config.target_error > 0 && config.store)
        throw UsageError("a checkpoint cannot be combined with a target error (its rounds are not saved)");
    p.basis = make_basis(config);
    aperture_strata(config.samples, p.width, p.height, p.nx, p.ny);
    p.ns = p.nx * p.ny;
    p.n_in = p.basis.incident_count();
    p.n_out = p.basis.exiting_count();
    p.slots = Slots(config.chroma, config.bin_variance);
    p.trace = config.trace;
    p.trace.colour = p.trace.colour || config.chroma || !scene_is_grey(scene);

    // More threads than cores only oversubscribes (and makes TBB warn); the result
    // is the same for any count. The cores are those this process may run on (an
    // MPI rank is bound to one core by default, taskset narrows them).
    const int cores = usable_cores();
    p.threads = config.threads > 0 ? std::min(config.threads, cores) : cores;

    // Memory: the tallies, and per incident cell in flight (one per thread) the
    // photon permutation and a group of batch tallies.
    const std::uint64_t per_cell = p.ns * sizeof(std::uint32_t) +
                                   std::min(kGroup, (p.ns + kBatch - 1) / kBatch) * std::uint64_t(p.n_out) *
                                       std::uint64_t(p.slots.stride) * sizeof(double);
    const std::uint64_t need = tally_bytes(config) + std::uint64_t(p.threads) * per_cell, have = physical_memory();
    if (have > 0 && need > have / 10 * 8)
        throw UsageError("this run needs " + std::to_string(need / (1 << 20)) +
                         " MiB (tallies, and per thread the photon order and batch tallies of a cell), more than "
                         "this machine's memory (" + std::to_string(have / (1 << 20)) + " MiB)");
    return p;
}

// An empty run: zero tallies of the sizes the plan gives.
RunTally empty_run(RunSide side, const Plan& p, const GenerateConfig& config) {
    RunTally run;
    run.side = side;
    run.n_in = p.n_in;
    run.n_out = p.n_out;
    const std::size_t cells = std::size_t(p.n_in) * p.n_out;
    run.trans.assign(cells, 0.0f);
    run.refl.assign(cells, 0.0f);
    if (config.chroma) {
        run.trans_x.assign(cells, 0.0f);
        run.trans_z.assign(cells, 0.0f);
        run.refl_x.assign(cells, 0.0f);
        run.refl_z.assign(cells, 0.0f);
    }
    if (config.bin_variance) {
        run.trans_var.assign(cells, 0.0f);
        run.refl_var.assign(cells, 0.0f);
    }
    run.cells.assign(p.n_in, CellTally{});
    return run;
}

// A round over ranks (distributed.h): every cell to trace as units, cells cut
// into batch ranges where there are few batches per lane and a batch's tally is
// small (Klems, small trees: 145 cells over more than 145 ranks, and the last
// large cells of a round), reassembled here in batch order.
template <class Restored, class Finish>
void distributed_round(Dispatcher& dispatch, const Plan& plan, const GenerateConfig& config, GenerateResult& res,
                       const std::vector<std::vector<std::uint64_t>>& add, const std::vector<std::vector<int>>& split,
                       const std::vector<std::vector<std::uint64_t>>& next_index, int round, bool adapt,
                       Restored&& restored, Finish&& finish, TallyPool& pool) {
    std::vector<Work> units;
    std::uint64_t batches = 0;
    for (std::size_t r = 0; r < res.runs.size(); ++r)
        for (int b = 0; b < plan.n_in; ++b) {
            if (add[r][b] == 0 || restored(r, b)) continue;
            Work w;
            w.run = int(r);
            w.side = res.runs[r].side;
            w.cell = b;
            w.round = round;
            w.coverage = round == 0;
            w.split = round == 0 ? plan.trace.split : split[r][b];
            w.within = adapt && round == 0;
            w.first = next_index[r][b];
            w.count = add[r][b];
            w.batch1 = w.batches();
            batches += w.batch1;
            units.push_back(w);
        }
    const std::uint64_t lanes = std::uint64_t(std::max(1, dispatch.lanes()));
    const bool small = std::uint64_t(plan.n_out) * std::uint64_t(plan.slots.stride) * sizeof(double) <= (1u << 20);
    const std::uint64_t per = std::max<std::uint64_t>(1, (batches + 8 * lanes - 1) / (8 * lanes));
    if (small) {
        std::vector<Work> cut;
        for (const Work& w : units) {
            if (w.batch1 <= per) {
                cut.push_back(w);
                continue;
            }
            for (std::uint64_t b0 = 0; b0 < w.batch1; b0 += per) {
                Work p = w;
                p.batch0 = b0;
                p.batch1 = std::min(w.batch1, b0 + per);
                cut.push_back(p);
            }
        }
        units = std::move(cut);
    }

    // Cut cells: their batches as they arrive, folded in order from batch 0.
    struct Assembly {
        std::uint64_t next = 0;  // the next batch to fold
        std::map<std::uint64_t, WorkResult> waiting;  // by first batch
        std::unique_ptr<TallyPool::Buffers> sum;
    };
    std::map<std::pair<int, int>, Assembly> cut;
    auto merge_whole = [&](WorkResult& w) {
        finish(std::size_t(w.work.run), w.work.cell, w.buffers->sum, w.split);
        pool.give(std::move(w.buffers));
    };
    // The pieces of cut cells (whole cells merge on rank 0's lanes).
    auto assemble = [&](WorkResult& w) {
        const std::size_t r = std::size_t(w.work.run);
        const int b = w.work.cell;
        Assembly& a = cut[{w.work.run, b}];
        const int s = w.split;
        const std::uint64_t total = w.work.batches();
        a.waiting.emplace(w.work.batch0, std::move(w));
        for (auto it = a.waiting.find(a.next); it != a.waiting.end(); it = a.waiting.find(a.next)) {
            for (BatchTally& t : it->second.pieces) {
                if (a.next++ == 0) {
                    a.sum = pool.take();
                    a.sum->sum = std::move(t);  // fold_batches: sum = batch 0, then adds
                } else {
                    a.sum->sum.add(t);
                }
            }
            a.waiting.erase(it);
        }
        if (a.next == total) {
            finish(r, b, a.sum->sum, s);
            pool.give(std::move(a.sum));
            cut.erase({int(r), b});
        }
    };
    dispatch.run(std::move(units), pool, assemble, merge_whole, config.cancel, config.progress);
}

}  // namespace

GenerateResult generate(const Scene& scene, const GenerateConfig& config) {
    const auto start = std::chrono::steady_clock::now();
    const Plan plan = plan_runs(scene, config);
    GenerateResult res;
    res.basis = plan.basis;
    res.nx = plan.nx;
    res.ny = plan.ny;
    res.photons_per_cell = plan.ns;
    res.rgb_transport = plan.trace.colour;
    res.diffuse = scene_is_diffuse(scene);
    res.threads = plan.threads;
    res.target.target = config.target_error;

    EmbreeDevice device;
    EmbreeScene rt(device, scene, config.embree_mode);
    const PhotonTracer tracer(scene, rt, config.box, plan.trace);

    std::vector<char> wanted(plan.n_in, config.only_cells.empty() ? 1 : 0);
    for (int b : config.only_cells)
        if (b >= 0 && b < plan.n_in) wanted[b] = 1;

    tbb::task_arena arena(plan.threads);
    TallyPool pool;  // fold_batches' buffers, reused from cell to cell
    std::vector<std::vector<std::uint64_t>> add;  // photons per cell of this round, per run
    // Target runs: each cell's split count and future photons (choose_splits, after
    // round 0; the split of the configuration until then), and round 0's figures.
    const bool target = config.target_error > 0;
    const int base = plan.trace.split;
    const bool adapt = target && config.adapt_split && base > 1;
    std::vector<std::vector<int>> split;
    std::vector<std::vector<Future>> future;
    std::vector<std::vector<RoundZero>> zero;
    // The next photon index of every cell (its sequences and streams continue
    // there; CellTally::photons counts only the photons its means hold).
    std::vector<std::vector<std::uint64_t>> next_index;
    // Ray queries of the photons a cell's means hold (the cost of its next ones).
    std::vector<std::vector<std::uint64_t>> rays_held;
    // Over ranks (ranks.h): rank 0 dispatches and keeps the tallies; every other
    // rank only traces the units it is sent, and returns no runs.
    std::unique_ptr<Dispatcher> dispatch;
    if (config.ranks) {
        const Fingerprint fp = plan_fingerprint(scene, config, plan);
        auto trace = [&](const Work& w) { return trace_work(w, plan, config, tracer, pool); };
        if (config.ranks->rank() != 0) {
            serve(*config.ranks, plan.threads, fp, trace, pool);
            device.check("tracing");
            res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            return res;
        }
        const std::size_t dense = std::size_t(plan.n_out) * std::size_t(plan.slots.stride) * sizeof(double);
        dispatch = std::make_unique<Dispatcher>(*config.ranks, plan.threads, fp, dense, trace);
    }
    for (RunSide side : {RunSide::backward, RunSide::forward}) {
        if (side == RunSide::backward ? !config.backward : !config.forward) continue;
        res.runs.push_back(empty_run(side, plan, config));
        add.emplace_back(plan.n_in, 0);
        for (int b = 0; b < plan.n_in; ++b) add.back()[b] = wanted[b] ? plan.ns : 0;
        split.emplace_back(plan.n_in, base);
        future.emplace_back(plan.n_in);
        zero.emplace_back(plan.n_in);
        next_index.emplace_back(plan.n_in, 0);
        rays_held.emplace_back(plan.n_in, 0);
    }
    for (int round = 0;; ++round) {
        // Per run and cell: the ray queries of this round's photons.
        std::vector<std::vector<std::uint64_t>> cell_rays(res.runs.size(), std::vector<std::uint64_t>(plan.n_in, 0));
        // A cell's tally of this round, folded: into its means (merge_cell) and its
        // round's figures; from worker threads, for different cells.
        auto finish = [&](std::size_t r, int b, const BatchTally& sum, int cell_split) {
            RunTally& run = res.runs[r];
            const std::uint64_t n = add[r][b];
            cell_rays[r][b] = sum.rays;
            if (round == 0) {
                split[r][b] = cell_split;
                zero[r][b] = {{sum.within_t, sum.within_r}, sum.rays};
            }
            rays_held[r][b] += sum.rays;
            merge_cell(sum, b, next_index[r][b], n, plan, run);
            next_index[r][b] += n;
            if (round == 0 && config.store) config.store->save(run.side, b, run, cell_rays[r][b]);
        };
        // Round 0 of a cell the checkpoint holds: restored, not traced.
        auto restored = [&](std::size_t r, int b) {
            if (round != 0 || !config.store || !config.store->restore(res.runs[r].side, b, res.runs[r], cell_rays[r][b]))
                return false;
            if (config.progress) config.progress->fetch_add(add[r][b], std::memory_order_relaxed);
            return true;
        };
        if (dispatch)
            distributed_round(*dispatch, plan, config, res, add, split, next_index, round, adapt, restored, finish, pool);
        else
            for (std::size_t r = 0; r < res.runs.size(); ++r) {
                const std::vector<std::uint64_t>& n = add[r];
                const RunSide side = res.runs[r].side;
                arena.execute([&] {
                    tbb::parallel_for(0, plan.n_in, [&](int b) {
                        if (n[b] == 0 || (config.cancel && config.cancel->load(std::memory_order_relaxed))) return;
                        if (restored(r, b)) return;
                        const int s = round == 0 ? coverage_split(tracer, plan, config, side, b, base) : split[r][b];
                        CellTracer cell(plan, config, tracer, side, s, adapt && round == 0);
                        cell.start_cell(b, next_index[r][b], n[b], round);
                        std::unique_ptr<TallyPool::Buffers> buffers = pool.take();
                        fold_batches(cell, (n[b] + kBatch - 1) / kBatch, *buffers);
                        finish(r, b, buffers->sum, s);
                        pool.give(std::move(buffers));
                    });
                });
            }
        device.check("tracing");
        if (config.cancel && config.cancel->load()) throw Cancelled();
        for (std::size_t r = 0; r < res.runs.size(); ++r) {
            calibrate_errors(res.runs[r]);
            for (int b = 0; b < plan.n_in; ++b) res.photons += add[r][b];
            for (std::uint64_t x : cell_rays[r]) res.rays += x;
        }
        res.target.rounds = round + 1;
        if (!target) break;

        res.errors = config.block_errors ? config.block_errors(res) : grid_block_errors(res);
        double worst = 0;
        for (const BlockError& e : res.errors) worst = std::max(worst, e.leaf_f_rms);
        res.target.worst = worst;
        res.target.met = worst <= config.target_error;
        std::uint64_t next = 0;
        if (!res.target.met && round + 1 < config.max_rounds) {
            const std::uint64_t left = config.max_photons > res.photons ? config.max_photons - res.photons : 0;
            // A cap that leaves less than one photon per cell, or 1% of the run, has stopped it.
            const std::uint64_t cells = std::uint64_t(plan.n_in) * res.runs.size();
            if (config.max_photons > 0 && (left < cells || left < res.photons / 100)) {
                res.target.capped = true;
            } else {
                // Future photons are like the ones a cell holds (measured: their
                // variance and rays), until a split count is chosen after round 0.
                for (std::size_t r = 0; r < res.runs.size(); ++r)
                    for (int b = 0; b < plan.n_in; ++b) {
                        const CellTally& c = res.runs[r].cells[b];
                        future[r][b].cost = c.photons ? double(rays_held[r][b]) / double(c.photons) : 1;
                        future[r][b].traced = wanted[b] != 0;
                        future[r][b].var[0] = future[r][b].var[1] = 0;
                    }
                for (const BlockError& e : res.errors)
                    for (std::size_t r = 0; r < res.runs.size(); ++r)
                        if (res.runs[r].side == e.side)
                            for (int b = 0; b < plan.n_in && std::size_t(b) < e.cell_var.size(); ++b)
                                future[r][b].var[e.transmission ? 0 : 1] =
                                    e.cell_var[b] * double(res.runs[r].cells[b].photons);
                // A cell whose split count changes starts afresh: its round-0 photons
                // were a pilot (at the old count their variance would weigh on the
                // mean), counted in the photons traced but not in its means; its
                // next round is a first round at the new count (its Neyman share,
                // at least Ns/4 photons: fewer leave its transmission too noisy to
                // plan with; at most Ns), whose measured variance plans the rounds
                // after it.
                std::vector<std::vector<char>> fresh(res.runs.size(), std::vector<char>(plan.n_in, 0));
                if (round == 0 && adapt && (config.max_photons == 0 || left >= 4 * res.photons)) {
                    const std::vector<std::vector<int>> split0 = split;
                    choose_splits(res.errors, res.runs, zero, base, config.target_error, split, future);
                    for (std::size_t r = 0; r < res.runs.size(); ++r)
                        for (int b = 0; b < plan.n_in; ++b)
                            if (split[r][b] != split0[r][b] && res.runs[r].cells[b].photons > 0) {
                                reset_cell(res.runs[r], b);
                                rays_held[r][b] = 0;
                                fresh[r][b] = 1;
                            }
                }
                add = next_round(res.errors, res.runs, future, config.target_error, res.photons,
                                 config.max_photons > 0 ? left : 0);
                // After the round at the chosen split counts, plan half of what its
                // measured variance asks for: the first splits' children are one
                // low-discrepancy set per round (SplitPoints), so a larger round's
                // photons carry less variance each than the measured ones, and the
                // full plan overshoots (glossy blinds: 1.08 % for a 1.5 % target,
                // 6.1 s; planned by halves 1.43 %, 4.0 s).
                if (round >= 1)
                    for (auto& v : add)
                        for (std::uint64_t& x : v)
                            if (x > 0) x = whole_replicates(x / 2);
                for (std::size_t r = 0; r < res.runs.size(); ++r)
                    for (int b = 0; b < plan.n_in; ++b)
                        if (fresh[r][b]) add[r][b] = whole_replicates(std::clamp<std::uint64_t>(add[r][b], plan.ns / 4, plan.ns));
                for (const auto& v : add)
                    for (std::uint64_t x : v) next += x;
                res.target.capped = config.max_photons > 0 && res.photons + next + cells >= config.max_photons;
            }
        }
        if (config.on_round) config.on_round({round, res.photons, worst, next});
        if (next == 0) break;
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (dispatch) {
        dispatch->finished();
        res.ranks = dispatch->ranks();
    }
    return res;
}

}  // namespace bsdf