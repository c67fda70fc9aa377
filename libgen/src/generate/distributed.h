// generate() over ranks (ranks.h, issue 22): the units of work rank 0 hands out,
// their results, the threads that trace them on every rank (Lanes), rank 0's
// dispatch of a round (Dispatcher) and the other ranks' loop (serve). Internal to
// src/generate/.
//
// Byte identity with a one-process run: a unit's tallies depend only on the seed,
// the run, the cell, its photons and its split count (cell_tracer.h), never on
// the rank or thread that traced it; a cell traced as one unit is folded by
// fold_batches as in one process, and a cell cut into batch ranges comes back
// batch by batch and is folded by rank 0 in batch order, exactly as fold_batches
// adds them. Each cell's merge (merge_cell) touches only that cell, so the order
// in which cells finish does not matter.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <atomic>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <tbb/task_arena.h>

#include <libgen/generate/ranks.h>

#include "cell_tracer.h"

namespace bsdf::detail {

// Photons [first, first + count) of incident cell `cell` of run `run` in round
// `round` (CellTracer::start_cell), of which this unit traces batches [batch0,
// batch1); the whole cell when they are all of its batches.
struct Work {
    int run = 0;           // index into GenerateResult::runs
    RunSide side = RunSide::backward;
    int cell = 0, round = 0;
    int split = 1;          // the cell's split count (with coverage: the base count)
    bool within = false;    // CellTracer's `within`
    bool coverage = false;  // the round-0 split count comes from coverage_split
    std::uint64_t first = 0, count = 0, batch0 = 0, batch1 = 0;
    std::uint64_t batches() const { return (count + kBatch - 1) / kBatch; }
    bool whole() const { return batch0 == 0 && batch1 == batches(); }
};

struct WorkResult {
    Work work;
    int split = 1;  // the split count traced
    // Whole cell: buffers->sum is the folded cell; otherwise `pieces` holds one
    // tally per batch of [batch0, batch1).
    std::unique_ptr<TallyPool::Buffers> buffers;
    std::vector<BatchTally> pieces;
    double seconds = 0;  // tracing time
    std::uint64_t rays = 0;
    bool merged = false;  // already handed to the round's merge on its lane (rank 0)
    int from = 0;         // the rank that traced it (rank 0's view)
    std::exception_ptr error;
};

// Traces one unit on the calling thread (a lane).
WorkResult trace_work(const Work& w, const Plan& plan, const GenerateConfig& config, const PhotonTracer& tracer,
                      TallyPool& pool);

// Wire formats (distributed_wire.cpp; native byte order: every rank runs the
// same build, which the hello message checks).
std::vector<char> encode_work(const Work& w);
Work decode_work(const std::vector<char>& bytes);
std::vector<char> encode_result(const WorkResult& r);
// Into a buffer from `pool` (whole cells) or pieces.
WorkResult decode_result(const std::vector<char>& bytes, TallyPool& pool);

// What a rank traces, as checksums (plan_fingerprint): rank 0 refuses a rank
// whose build, scene or options differ from its own, naming which.
struct Fingerprint {
    std::uint64_t build = 0;   // the executable's GNU build ID and the number layout
    std::uint64_t scene = 0;   // scene_fingerprint: geometry and materials as traced
    std::uint64_t config = 0;  // the tracing options and the plan
};

// What each rank sends rank 0 when a generate() starts.
struct Hello {
    Fingerprint fingerprint;
    int threads = 1;
    std::string host;
};
std::vector<char> encode_hello(const Hello& h);
Hello decode_hello(const std::vector<char>& bytes);

// `threads` threads on this rank, each tracing one unit at a time (inside a
// task arena of as many slots, all reserved for them).
class Lanes {
public:
    // `merge` (rank 0): takes another rank's result message and its rank,
    // decodes it and merges it where it can (WorkResult::merged); lanes take
    // such messages before units, so that rank 0's merging keeps up with many
    // ranks and the ranks are not sent more units before their results merge.
    using Merge = std::function<WorkResult(std::vector<char>& message, int from)>;
    Lanes(int threads, std::function<WorkResult(const Work&)> trace, Merge merge = nullptr);
    ~Lanes();
    Lanes(const Lanes&) = delete;
    Lanes& operator=(const Lanes&) = delete;
    void push(const Work& w);
    void push_all(std::vector<Work> units);
    // Takes a unit no lane has started (for another rank); false when none is left.
    bool steal(Work& w);
    // Forgets the units no lane has started (cancel); how many.
    std::size_t drop();
    void push_merge(std::vector<char> message, int from);
    // A finished unit, waiting at most wait_us microseconds for one.
    bool pop(WorkResult& r, int wait_us);
    int threads() const { return int(threads_.size()); }

private:
    void lane();
    std::function<WorkResult(const Work&)> trace_;
    Merge merge_;
    mutable std::mutex mutex_;
    std::condition_variable work_cv_, done_cv_;
    std::deque<Work> todo_;
    std::deque<std::pair<std::vector<char>, int>> merges_;
    std::deque<WorkResult> done_;
    bool stop_ = false;
    std::unique_ptr<tbb::task_arena> arena_;
    std::vector<std::thread> threads_;
};

// Message tags.
enum Tag : int { kHello = 1, kWork = 2, kResult = 3, kEnd = 4, kError = 5 };

Fingerprint plan_fingerprint(const Scene& scene, const GenerateConfig& config, const Plan& plan);

// Rank 0: opens the generate() on every rank (their hellos), runs rounds of
// units over all ranks and its own lanes, and closes it.
class Dispatcher {
public:
    // `dense_bytes`: a cell's tally, dense (the size of a result before any came).
    Dispatcher(RankLink& link, int threads, const Fingerprint& fingerprint, std::size_t dense_bytes,
               std::function<WorkResult(const Work&)> trace);
    ~Dispatcher();  // closes (kEnd to every rank)
    // Traces `units` over the ranks, longest first. Whole cells, from any rank,
    // go to `merge_whole` on a lane of rank 0 (cells merge independently, and
    // so in parallel, as in one process); the pieces of cut cells go to
    // `assemble` on this thread, in the order they arrive. `pool` holds the
    // buffers of results from other ranks. `cancel`: stop handing out units.
    void run(std::vector<Work> units, TallyPool& pool, const std::function<void(WorkResult&)>& assemble,
             const std::function<void(WorkResult&)>& merge_whole, const std::atomic<bool>* cancel,
             std::atomic<std::uint64_t>* progress);
    // The call's last round is done: closing tells the ranks it succeeded
    // (without it, they throw Cancelled).
    void finished() { closed_ = true; }
    const std::vector<RankFigures>& ranks() const { return ranks_; }
    int lanes() const;  // threads over all ranks

private:
    void open(const Fingerprint& fingerprint);  // every rank's hello
    RankLink& link_;
    const std::function<void(WorkResult&)>* merge_whole_ = nullptr;  // during run()
    TallyPool* pool_ = nullptr;                                       // during run()
    std::size_t dense_bytes_ = 0;
    Lanes local_;
    std::vector<RankFigures> ranks_;
    bool closed_ = false;
};

// Ranks other than 0: the generate() call's loop, tracing the units rank 0
// sends until it closes the call.
void serve(RankLink& link, int threads, const Fingerprint& fingerprint, std::function<WorkResult(const Work&)> trace,
           TallyPool& pool);

}  // namespace bsdf::detail
