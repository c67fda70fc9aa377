// generate() over ranks (distributed.h).
#include "distributed.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <stdexcept>

#include <unistd.h>

#include <tbb/task_arena.h>

#include <libreduce/core/error.h>

namespace bsdf::detail {

namespace {

using Clock = std::chrono::steady_clock;

// Photons of a unit's batch range.
std::uint64_t unit_photons(const Work& u) {
    return std::min(u.count, u.batch1 * kBatch) - std::min(u.count, u.batch0 * kBatch);
}

std::uint64_t result_rays(const WorkResult& r) {
    if (r.buffers) return r.buffers->sum.rays;
    std::uint64_t n = 0;
    for (const BatchTally& t : r.pieces) n += t.rays;
    return n;
}

std::string host_name() {
    char buf[256] = {};
    if (gethostname(buf, sizeof buf - 1) != 0) return "?";
    return buf;
}

}  // namespace

WorkResult trace_work(const Work& w, const Plan& plan, const GenerateConfig& config, const PhotonTracer& tracer,
                      TallyPool& pool) {
    const auto t0 = Clock::now();
    WorkResult r;
    r.work = w;
    try {
        r.split = w.coverage ? coverage_split(tracer, plan, config, w.side, w.cell, w.split) : w.split;
        CellTracer cell(plan, config, tracer, w.side, r.split, w.within);
        cell.start_cell(w.cell, w.first, w.count, w.round);
        if (w.whole()) {
            r.buffers = pool.take();
            fold_batches(cell, w.batches(), *r.buffers);
        } else {
            r.pieces.resize(w.batch1 - w.batch0);
            for (std::uint64_t bi = w.batch0; bi < w.batch1; ++bi) cell.trace_batch(bi, r.pieces[bi - w.batch0]);
        }
        r.rays = result_rays(r);
    } catch (...) {
        r.error = std::current_exception();
    }
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
}

// ---- Lanes ----

Lanes::Lanes(int threads, std::function<WorkResult(const Work&)> trace, Merge merge)
    : trace_(std::move(trace)), merge_(std::move(merge)) {
    threads = std::max(1, threads);
    // All slots reserved for the lanes: a unit runs on its lane's thread alone
    // (fold_batches' parallel_for then runs serially), and no TBB worker joins.
    arena_ = std::make_unique<tbb::task_arena>(threads, unsigned(threads));
    for (int k = 0; k < threads; ++k) threads_.emplace_back([this] { lane(); });
}

Lanes::~Lanes() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        stop_ = true;
    }
    work_cv_.notify_all();
    for (std::thread& t : threads_) t.join();
}

void Lanes::push(const Work& w) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        todo_.push_back(w);
    }
    work_cv_.notify_one();
}

void Lanes::push_all(std::vector<Work> units) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        for (Work& w : units) todo_.push_back(w);
    }
    work_cv_.notify_all();
}

bool Lanes::steal(Work& w) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (todo_.empty()) return false;
    w = todo_.front();
    todo_.pop_front();
    return true;
}

void Lanes::push_merge(std::vector<char> message, int from) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        merges_.emplace_back(std::move(message), from);
    }
    work_cv_.notify_one();
}

std::size_t Lanes::drop() {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::size_t n = todo_.size();
    todo_.clear();
    return n;
}

bool Lanes::pop(WorkResult& r, int wait_us) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (done_.empty() && wait_us > 0)
        done_cv_.wait_for(lock, std::chrono::microseconds(wait_us), [this] { return !done_.empty(); });
    if (done_.empty()) return false;
    r = std::move(done_.front());
    done_.pop_front();
    return true;
}

void Lanes::lane() {
    for (;;) {
        Work w;
        std::vector<char> message;
        int from = -1;
        {
            std::unique_lock<std::mutex> lock(mutex_);
            work_cv_.wait(lock, [this] { return stop_ || !todo_.empty() || !merges_.empty(); });
            if (stop_) return;
            if (!merges_.empty()) {
                message = std::move(merges_.front().first);
                from = merges_.front().second;
                merges_.pop_front();
            } else {
                w = todo_.front();
                todo_.pop_front();
            }
        }
        WorkResult r;
        if (from >= 0) {
            try {
                r = merge_(message, from);
            } catch (...) {
                r.error = std::current_exception();
                r.from = from;
            }
        } else {
            arena_->execute([&] { r = trace_(w); });
        }
        bool last = false;
        {
            std::lock_guard<std::mutex> lock(mutex_);
            done_.push_back(std::move(r));
            last = todo_.empty() && merges_.empty();
        }
        // Whoever pops polls; a wake-up per unit would cost a context switch on
        // a busy core. Only the end of the queue is told at once.
        if (last) done_cv_.notify_one();
    }
}

// ---- rank 0 ----

// Result bytes the other ranks may have in flight to rank 0 at once (issue 22:
// rank 0's memory is the tallies plus the cells in flight). At -t4 7, 335 kB a
// result, that is 3200 units: 100 ranks of 32 threads fully fed.
constexpr std::size_t kFlight = std::size_t(1) << 30;

Dispatcher::Dispatcher(RankLink& link, int threads, const Fingerprint& fingerprint, std::size_t dense_bytes,
                       std::function<WorkResult(const Work&)> trace)
    : link_(link),
      dense_bytes_(dense_bytes),
      local_(
          threads,
          [this, trace = std::move(trace)](const Work& w) {
              WorkResult r = trace(w);
              if (!r.error && r.work.whole() && merge_whole_) {
                  (*merge_whole_)(r);
                  r.merged = true;
              }
              return r;
          },
          // Another rank's result, on a lane: decoded and, a whole cell, merged.
          [this](std::vector<char>& message, int from) {
              WorkResult r = decode_result(message, *pool_);
              r.from = from;
              if (r.work.whole()) {
                  (*merge_whole_)(r);
                  r.merged = true;
              }
              return r;
          }) {
    ranks_.resize(std::size_t(link.size()));
    for (std::size_t k = 0; k < ranks_.size(); ++k) ranks_[k].rank = int(k);
    ranks_[0].threads = local_.threads();
    ranks_[0].host = host_name();
    try {
        open(fingerprint);
    } catch (...) {
        for (int k = 1; k < link_.size(); ++k) link_.send(k, kEnd, std::vector<char>{0});  // the ranks give up too
        link_.flush();
        throw;
    }
}

void Dispatcher::open(const Fingerprint& fingerprint) {
    RankLink& link = link_;
    for (int got = 1; got < link.size();) {
        int from = 0, tag = 0;
        std::vector<char> bytes;
        receive_any(link, from, tag, bytes);
        if (tag == kError) throw std::runtime_error("rank " + std::to_string(from) + ": " + std::string(bytes.begin(), bytes.end()));
        if (tag != kHello || from <= 0 || from >= link.size())
            throw std::runtime_error("rank " + std::to_string(from) + " sent message " + std::to_string(tag) +
                                     " before its hello");
        const Hello h = decode_hello(bytes);
        ranks_[std::size_t(from)].threads = std::max(1, h.threads);
        ranks_[std::size_t(from)].host = h.host;
        const std::string who = "rank " + std::to_string(from) + " (" + h.host + ")";
        char a[20], b[20];
        auto hex = [](char* out, std::uint64_t v) { std::snprintf(out, 20, "%016llx", (unsigned long long)v); };
        if (h.fingerprint.build != fingerprint.build) {
            hex(a, h.fingerprint.build), hex(b, fingerprint.build);
            throw UsageError(who + " runs another genbsdf build than rank 0 (build " + a + ", rank 0's " + b +
                             "): every rank must run the same executable");
        }
        if (h.fingerprint.scene != fingerprint.scene) {
            hex(a, h.fingerprint.scene), hex(b, fingerprint.scene);
            throw UsageError(who + " traces another scene than rank 0 (scene checksum " + a + ", rank 0's " + b +
                             "): every rank must read the same input files");
        }
        if (h.fingerprint.config != fingerprint.config)
            throw UsageError(who + " traces with other options than rank 0 (the sampling, box, seed or tracing "
                                   "options differ): every rank must run the same command");
        ++got;
    }
}

Dispatcher::~Dispatcher() {
    // kEnd: 1 when the call finished, 0 when rank 0 gave up (the ranks throw).
    for (int k = 1; k < link_.size(); ++k) link_.send(k, kEnd, std::vector<char>{char(closed_ ? 1 : 0)});
    link_.flush();
}

int Dispatcher::lanes() const {
    int n = 0;
    for (const RankFigures& r : ranks_) n += r.threads;
    return n;
}

void Dispatcher::run(std::vector<Work> units, TallyPool& pool, const std::function<void(WorkResult&)>& assemble,
                     const std::function<void(WorkResult&)>& merge_whole, const std::atomic<bool>* cancel,
                     std::atomic<std::uint64_t>* progress) {
    // Set before any unit is pushed (the lanes' queue orders it), cleared after
    // the last result is back.
    merge_whole_ = &merge_whole;
    pool_ = &pool;
    struct Clear {
        Dispatcher& d;
        ~Clear() {
            d.merge_whole_ = nullptr;
            d.pool_ = nullptr;
        }
    } clear{*this};
    std::stable_sort(units.begin(), units.end(),
                     [](const Work& a, const Work& b) { return a.batch1 - a.batch0 > b.batch1 - b.batch0; });
    const int R = link_.size();
    const std::size_t total = units.size();
    // Every unit goes into rank 0's lanes' queue, from which its lanes take
    // them and from which this thread takes the other ranks' (dynamic balance,
    // longest first). A rank holds units for about 40 ms of its lanes' work at
    // once, so that no lane waits for a round trip, and this thread wakes about
    // every 2 ms, not once per unit.
    local_.push_all(std::move(units));
    std::vector<int> held(std::size_t(R), 0);
    const auto all_lanes = std::size_t(lanes());
    std::size_t remote_held = 0, results = 0, result_total = 0;
    const std::size_t dense_bytes = dense_bytes_;
    std::size_t finished = 0;
    double unit_seconds = 0;  // mean tracing time of a unit so far
    auto done = [&](int rank, WorkResult& r) {
        if (rank != 0) {  // rank 0's lanes take from the queue themselves
            --held[std::size_t(rank)];
            --remote_held;
        }
        ++finished;
        if (r.error) std::rethrow_exception(r.error);
        RankFigures& info = ranks_[std::size_t(rank)];
        const std::uint64_t n = unit_photons(r.work);
        info.photons += n;
        info.rays += r.rays;
        info.busy += r.seconds;
        unit_seconds += (r.seconds - unit_seconds) / double(finished);
        if (rank != 0 && progress) progress->fetch_add(n, std::memory_order_relaxed);
        if (!r.merged) assemble(r);
    };
    int from = 0, tag = 0;
    std::vector<char> bytes;
    auto take = [&] {
        if (tag == kResult) {
            // Merged on a lane of this rank; the rank's units stay held until
            // then, so it gets more work only as fast as rank 0 merges.
            ranks_[std::size_t(from)].bytes += bytes.size();
            ++results;
            result_total += bytes.size();
            local_.push_merge(std::move(bytes), from);
        } else if (tag == kError) {
            throw std::runtime_error("rank " + std::to_string(from) + " (" + ranks_[std::size_t(from)].host +
                                     "): " + std::string(bytes.begin(), bytes.end()));
        } else {
            throw std::runtime_error("rank " + std::to_string(from) + " sent message " + std::to_string(tag) +
                                     " during a round");
        }
    };
    std::size_t dropped = 0;  // units not started when cancelled
    for (;;) {
        if (cancel && cancel->load(std::memory_order_relaxed)) dropped += local_.drop();
        // Rank 0's memory: the units held by other ranks are results on their
        // way here, so all ranks together hold at most kFlight bytes of them
        // (at the mean result size so far; a dense tally's quarter before any).
        const double result_bytes =
            results > 0 ? double(result_total) / double(results)
                        : double(dense_bytes) / 4;
        const auto flight = std::size_t(std::max(double(R - 1), double(kFlight) / std::max(result_bytes, 1.0)));
        for (int k = 1; k < R; ++k) {
            const int lanes = ranks_[std::size_t(k)].threads;
            // About 40 ms of work, but never more than the rank's share of the
            // round by its lanes: a round of few units must not go to one rank.
            const int fair = int((total * std::size_t(lanes) + all_lanes - 1) / all_lanes);
            const int cap = std::min(fair, std::clamp(int(lanes * std::ceil(0.04 / std::max(unit_seconds, 1e-4))),
                                                      3 * lanes, 64 * lanes));
            Work w;
            while (held[std::size_t(k)] < cap && remote_held < flight && local_.steal(w)) {
                std::vector<char> m = encode_work(w);
                ranks_[std::size_t(k)].bytes += m.size();
                link_.send(k, kWork, std::move(m));
                ++held[std::size_t(k)];
                ++remote_held;
            }
        }
        WorkResult r;
        while (local_.pop(r, 0)) done(r.from, r);
        while (link_.receive(from, tag, bytes, 0)) take();
        if (finished + dropped == total) break;
        if (R > 1) {
            if (link_.receive(from, tag, bytes, 2000)) take();
        } else if (local_.pop(r, 1000)) {
            done(r.from, r);
        }
    }
}

// ---- the other ranks ----

void serve(RankLink& link, int threads, const Fingerprint& fingerprint, std::function<WorkResult(const Work&)> trace,
           TallyPool& pool) {
    Lanes lanes(threads, std::move(trace));
    {
        link.send(0, kHello, encode_hello({fingerprint, lanes.threads(), host_name()}));
    }
    auto send_result = [&](WorkResult& r) {
        if (r.error) {
            std::string what = "tracing failed";
            try {
                std::rethrow_exception(r.error);
            } catch (const std::exception& e) {
                what = e.what();
            } catch (...) {
            }
            link.send(0, kError, std::vector<char>(what.begin(), what.end()));
            link.flush();
            std::rethrow_exception(r.error);
        }
        link.send(0, kResult, encode_result(r));
        if (r.buffers) pool.give(std::move(r.buffers));
    };
    for (;;) {
        bool got = false;
        WorkResult r;
        while (lanes.pop(r, 0)) {
            send_result(r);
            got = true;
        }
        int from = 0, tag = 0;
        std::vector<char> bytes;
        auto take = [&] {
            if (tag == kWork) {
                lanes.push(decode_work(bytes));
                return true;
            }
            if (tag == kEnd) {
                link.flush();
                if (bytes.empty() || bytes[0] == 0) throw Cancelled();
                return false;
            }
            throw std::runtime_error("rank 0 sent message " + std::to_string(tag) + " to rank " +
                                     std::to_string(link.rank()));
        };
        while (link.receive(from, tag, bytes, 0)) {
            if (!take()) return;
            got = true;
        }
        if (got) continue;
        if (link.receive(from, tag, bytes, 2000) && !take()) return;
    }
}

}  // namespace bsdf::detail
