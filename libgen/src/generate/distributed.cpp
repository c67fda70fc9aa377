// generate() over ranks (distributed.h).
#include "distributed.h"

#include <algorithm>
#include <cmath>
#include <bit>
#include <chrono>
#include <cstring>
#include <stdexcept>

#include <unistd.h>

#include <tbb/task_arena.h>

#include <libgen/generate/checkpoint.h>
#include <libreduce/core/error.h>

namespace bsdf::detail {

namespace {

using Clock = std::chrono::steady_clock;

// Raw values in and out of a message (native layout, one build: the hello checks it).
class Writer {
public:
    template <class T> void put(const T& v) {
        const auto* p = reinterpret_cast<const char*>(&v);
        bytes.insert(bytes.end(), p, p + sizeof(T));
    }
    void put_string(const std::string& s) {
        put(std::uint64_t(s.size()));
        bytes.insert(bytes.end(), s.begin(), s.end());
    }
    std::vector<char> bytes;
};

class Reader {
public:
    explicit Reader(const std::vector<char>& b) : b_(b) {}
    template <class T> T get() {
        T v;
        need(sizeof(T));
        std::memcpy(&v, b_.data() + at_, sizeof(T));
        at_ += sizeof(T);
        return v;
    }
    // The bytes of n values of T in place (unaligned: copy them out with memcpy).
    template <class T> const char* take(std::size_t n) {
        need(n * sizeof(T));
        const char* p = b_.data() + at_;
        at_ += n * sizeof(T);
        return p;
    }
    std::string get_string() {
        const auto n = get<std::uint64_t>();
        need(n);
        std::string s(b_.data() + at_, n);
        at_ += n;
        return s;
    }

private:
    void need(std::size_t n) const {
        if (at_ + n > b_.size()) throw std::runtime_error("a message between ranks is truncated");
    }
    const std::vector<char>& b_;
    std::size_t at_ = 0;
};

void put_work(Writer& w, const Work& u) {
    w.put(u.id);
    w.put(std::int32_t(u.run));
    w.put(std::int32_t(u.side == RunSide::backward ? 0 : 1));
    w.put(std::int32_t(u.cell));
    w.put(std::int32_t(u.round));
    w.put(std::int32_t(u.split));
    w.put(std::uint8_t(u.within));
    w.put(std::uint8_t(u.coverage));
    w.put(u.first);
    w.put(u.count);
    w.put(u.batch0);
    w.put(u.batch1);
}

Work get_work(Reader& r) {
    Work u;
    u.id = r.get<std::uint32_t>();
    u.run = r.get<std::int32_t>();
    u.side = r.get<std::int32_t>() == 0 ? RunSide::backward : RunSide::forward;
    u.cell = r.get<std::int32_t>();
    u.round = r.get<std::int32_t>();
    u.split = r.get<std::int32_t>();
    u.within = r.get<std::uint8_t>() != 0;
    u.coverage = r.get<std::uint8_t>() != 0;
    u.first = r.get<std::uint64_t>();
    u.count = r.get<std::uint64_t>();
    u.batch0 = r.get<std::uint64_t>();
    u.batch1 = r.get<std::uint64_t>();
    return u;
}

// A tally's bins, sparse: per exiting bin a mask of its non-zero slots (a
// tree's bins are mostly zero in most replicates' slots), then those values.
// Exact: the values are copied bit for bit, and a zero slot is +0 (sums of
// non-negative weights from +0).
void put_bins(Writer& w, const BatchTally& t) {
    const int stride = t.stride;
    const std::size_t n = std::size_t(t.n_out);
    std::vector<char>& out = w.bytes;
    const std::size_t at = out.size();
    out.resize(at + n * (sizeof(std::uint32_t) + std::size_t(stride) * sizeof(double)));
    char* p = out.data() + at;
    for (std::size_t j = 0; j < n; ++j) {
        const double* v = &t.bins[j * std::size_t(stride)];
        char* head = p;
        p += sizeof(std::uint32_t);
        std::uint32_t mask = 0;
        // Branch-free: every value is written, and kept by advancing past it
        // only when it is not zero (the slots' zeros are unpredictable).
        for (int a = 0; a < stride; ++a) {
            std::memcpy(p, &v[a], sizeof(double));
            const std::uint32_t nz = std::bit_cast<std::uint64_t>(v[a]) != 0;
            mask |= nz << a;
            p += nz * sizeof(double);
        }
        std::memcpy(head, &mask, sizeof mask);
    }
    out.resize(std::size_t(p - out.data()));
}

void put_tally(Writer& w, const BatchTally& t) {
    w.put(std::int32_t(t.n_out));
    w.put(std::int32_t(t.stride));
    put_bins(w, t);
    for (double v : {t.t, t.t2, t.r, t.r2, t.absorbed, t.lost, t.within_t, t.within_r}) w.put(v);
    for (int m = 0; m < kReplicates; ++m) {
        w.put(t.rep_t[m]);
        w.put(t.rep_r[m]);
    }
    w.put(t.rays);
}

void get_tally(Reader& r, BatchTally& t) {
    t.n_out = r.get<std::int32_t>();
    t.stride = r.get<std::int32_t>();
    if (t.n_out < 0 || t.stride < 1 || t.stride > 32) throw std::runtime_error("a tally between ranks is malformed");
    t.bins.assign(std::size_t(t.n_out) * std::size_t(t.stride), 0.0);
    for (std::size_t j = 0; j < std::size_t(t.n_out); ++j) {
        auto mask = r.get<std::uint32_t>();
        if (t.stride < 32 && (mask >> t.stride) != 0) throw std::runtime_error("a tally between ranks is malformed");
        double* v = &t.bins[j * std::size_t(t.stride)];
        const char* x = r.take<double>(std::size_t(std::popcount(mask)));
        for (; mask != 0; mask &= mask - 1, x += sizeof(double)) std::memcpy(&v[std::countr_zero(mask)], x, sizeof(double));
    }
    for (double* v : {&t.t, &t.t2, &t.r, &t.r2, &t.absorbed, &t.lost, &t.within_t, &t.within_r}) *v = r.get<double>();
    for (int m = 0; m < kReplicates; ++m) {
        t.rep_t[m] = r.get<double>();
        t.rep_r[m] = r.get<double>();
    }
    t.rays = r.get<std::uint64_t>();
}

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

// Waits for the next message, however long it takes (another rank's death ends
// the whole job under mpirun).
void receive_blocking(RankLink& link, int& from, int& tag, std::vector<char>& bytes) {
    while (!link.receive(from, tag, bytes, 2000)) {
    }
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

std::vector<char> encode_work(const Work& w) {
    Writer out;
    put_work(out, w);
    return std::move(out.bytes);
}

Work decode_work(const std::vector<char>& bytes) {
    Reader in(bytes);
    return get_work(in);
}

std::vector<char> encode_result(const WorkResult& r) {
    Writer out;
    put_work(out, r.work);
    out.put(std::int32_t(r.split));
    out.put(r.seconds);
    out.put(r.rays);
    out.put(std::uint64_t(r.buffers ? 1 : r.pieces.size()));
    if (r.buffers) put_tally(out, r.buffers->sum);
    else
        for (const BatchTally& t : r.pieces) put_tally(out, t);
    return std::move(out.bytes);
}

WorkResult decode_result(const std::vector<char>& bytes, TallyPool& pool) {
    Reader in(bytes);
    WorkResult r;
    r.work = get_work(in);
    r.split = in.get<std::int32_t>();
    r.seconds = in.get<double>();
    r.rays = in.get<std::uint64_t>();
    const auto n = in.get<std::uint64_t>();
    if (r.work.whole()) {
        if (n != 1) throw std::runtime_error("a whole cell's result holds " + std::to_string(n) + " tallies");
        r.buffers = pool.take();
        get_tally(in, r.buffers->sum);
    } else {
        if (n != r.work.batch1 - r.work.batch0) throw std::runtime_error("a batch range's result has the wrong size");
        r.pieces.resize(n);
        for (BatchTally& t : r.pieces) get_tally(in, t);
    }
    return r;
}

std::uint64_t plan_fingerprint(const Scene& scene, const GenerateConfig& config, const Plan& plan) {
    std::uint64_t h = scene_fingerprint(scene);
    const std::string format = CheckpointKey::default_format();
    h = fnv1a(format.data(), format.size(), h);
    auto mix = [&h](const auto& v) { h = fnv1a(&v, sizeof v, h); };
    for (double v : {config.box.lo.x, config.box.lo.y, config.box.lo.z, config.box.hi.x, config.box.hi.y,
                     config.box.hi.z, plan.trace.weight_cutoff, plan.trace.specular_branch})
        mix(v);
    for (std::uint64_t v : {config.seed, plan.ns, std::uint64_t(plan.n_in), std::uint64_t(plan.n_out),
                            std::uint64_t(plan.slots.stride), std::uint64_t(plan.trace.split),
                            std::uint64_t(plan.trace.colour), std::uint64_t(plan.trace.max_diffuse),
                            std::uint64_t(plan.trace.max_reflections), std::uint64_t(plan.trace.periodic),
                            std::uint64_t(plan.trace.split_rule), std::uint64_t(plan.trace.split_specular),
                            std::uint64_t(config.coverage), std::uint64_t(config.target_error > 0),
                            std::uint64_t(kBatch), std::uint64_t(kReplicates)})
        mix(v);
    return h;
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
        ++in_flight_;
    }
    work_cv_.notify_one();
}

void Lanes::push_all(std::vector<Work> units) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        for (Work& w : units) todo_.push_back(w);
        in_flight_ += int(units.size());
    }
    work_cv_.notify_all();
}

bool Lanes::steal(Work& w) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (todo_.empty()) return false;
    w = todo_.front();
    todo_.pop_front();
    --in_flight_;
    return true;
}

void Lanes::push_merge(std::vector<char> message, int from) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        merges_.emplace_back(std::move(message), from);
        ++in_flight_;
    }
    work_cv_.notify_one();
}

std::size_t Lanes::drop() {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::size_t n = todo_.size();
    in_flight_ -= int(n);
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
    --in_flight_;
    return true;
}

int Lanes::in_flight() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return in_flight_;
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

Dispatcher::Dispatcher(RankLink& link, int threads, std::uint64_t fingerprint,
                       std::function<WorkResult(const Work&)> trace)
    : link_(link),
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

void Dispatcher::open(std::uint64_t fingerprint) {
    RankLink& link = link_;
    for (int got = 1; got < link.size();) {
        int from = 0, tag = 0;
        std::vector<char> bytes;
        receive_blocking(link, from, tag, bytes);
        if (tag == kError) throw std::runtime_error("rank " + std::to_string(from) + ": " + std::string(bytes.begin(), bytes.end()));
        if (tag != kHello || from <= 0 || from >= link.size())
            throw std::runtime_error("rank " + std::to_string(from) + " sent message " + std::to_string(tag) +
                                     " before its hello");
        Reader in(bytes);
        const auto fp = in.get<std::uint64_t>();
        ranks_[std::size_t(from)].threads = std::max(1, in.get<std::int32_t>());
        ranks_[std::size_t(from)].host = in.get_string();
        if (fp != fingerprint)
            throw UsageError("rank " + std::to_string(from) + " (" + ranks_[std::size_t(from)].host +
                             ") traces another scene, configuration or build than rank 0: every rank must run the "
                             "same command on the same files with the same genbsdf");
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
    for (const RankInfo& r : ranks_) n += r.threads;
    return n;
}

void Dispatcher::run(std::vector<Work> units, TallyPool& pool, const std::function<void(WorkResult&)>& finish,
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
    std::size_t finished = 0;
    double unit_seconds = 0;  // mean tracing time of a unit so far
    auto done = [&](int rank, WorkResult& r) {
        if (rank != 0) --held[std::size_t(rank)];  // rank 0's lanes take from the queue themselves
        ++finished;
        if (r.error) std::rethrow_exception(r.error);
        RankInfo& info = ranks_[std::size_t(rank)];
        const std::uint64_t n = unit_photons(r.work);
        info.photons += n;
        info.rays += r.rays;
        info.busy += r.seconds;
        unit_seconds += (r.seconds - unit_seconds) / double(finished);
        if (rank != 0 && progress) progress->fetch_add(n, std::memory_order_relaxed);
        if (!r.merged) finish(r);
    };
    int from = 0, tag = 0;
    std::vector<char> bytes;
    auto take = [&] {
        if (tag == kResult) {
            // Merged on a lane of this rank; the rank's units stay held until
            // then, so it gets more work only as fast as rank 0 merges.
            ranks_[std::size_t(from)].bytes += bytes.size();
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
        for (int k = 1; k < R; ++k) {
            const int lanes = ranks_[std::size_t(k)].threads;
            const int cap = std::clamp(int(lanes * std::ceil(0.04 / std::max(unit_seconds, 1e-4))), 3 * lanes, 64 * lanes);
            Work w;
            while (held[std::size_t(k)] < cap && local_.steal(w)) {
                std::vector<char> m = encode_work(w);
                ranks_[std::size_t(k)].bytes += m.size();
                link_.send(k, kWork, std::move(m));
                ++held[std::size_t(k)];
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

void serve(RankLink& link, int threads, std::uint64_t fingerprint, std::function<WorkResult(const Work&)> trace,
           TallyPool& pool) {
    Lanes lanes(threads, std::move(trace));
    {
        Writer hello;
        hello.put(fingerprint);
        hello.put(std::int32_t(lanes.threads()));
        hello.put_string(host_name());
        link.send(0, kHello, std::move(hello.bytes));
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
