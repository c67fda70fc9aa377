// The wire formats of generate() over ranks (distributed.h): units, results
// (tallies sparse, bit for bit) and hellos, in the native layout of one build.
#include "distributed.h"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#include <elf.h>
#include <link.h>

#include <libgen/generate/checkpoint.h>

namespace bsdf::detail {

namespace {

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

}  // namespace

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

namespace {

// The GNU build ID of the executable (ld --build-id, Debian's default): a hash
// of its contents, the same for copies of one binary on every host.
int find_build_id(dl_phdr_info* info, std::size_t, void* out) {
    auto& id = *static_cast<std::string*>(out);
    for (int k = 0; k < info->dlpi_phnum; ++k) {
        const ElfW(Phdr)& ph = info->dlpi_phdr[k];
        if (ph.p_type != PT_NOTE) continue;
        const char* p = reinterpret_cast<const char*>(info->dlpi_addr + ph.p_vaddr);
        const char* end = p + ph.p_memsz;
        while (p + sizeof(ElfW(Nhdr)) <= end) {
            ElfW(Nhdr) n;
            std::memcpy(&n, p, sizeof n);
            const char* name = p + sizeof n;
            const char* desc = name + ((n.n_namesz + 3) & ~3u);
            if (desc + n.n_descsz > end) break;
            if (n.n_type == NT_GNU_BUILD_ID && n.n_namesz == 4 && std::memcmp(name, "GNU", 4) == 0) {
                id.assign(desc, n.n_descsz);
                return 1;
            }
            p = desc + ((n.n_descsz + 3) & ~3u);
        }
    }
    return 1;  // the first object is the executable: stop there
}

}  // namespace

Fingerprint plan_fingerprint(const Scene& scene, const GenerateConfig& config, const Plan& plan) {
    Fingerprint f;
    std::string build;
    dl_iterate_phdr(find_build_id, &build);
    build += CheckpointKey::default_format();
    build += __VERSION__;
    f.build = fnv1a(build.data(), build.size());
    f.scene = scene_fingerprint(scene);
    std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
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
    f.config = h;
    return f;
}

std::vector<char> encode_hello(const Hello& h) {
    Writer out;
    out.put(h.fingerprint.build);
    out.put(h.fingerprint.scene);
    out.put(h.fingerprint.config);
    out.put(std::int32_t(h.threads));
    out.put_string(h.host);
    return std::move(out.bytes);
}

Hello decode_hello(const std::vector<char>& bytes) {
    Reader in(bytes);
    Hello h;
    h.fingerprint.build = in.get<std::uint64_t>();
    h.fingerprint.scene = in.get<std::uint64_t>();
    h.fingerprint.config = in.get<std::uint64_t>();
    h.threads = in.get<std::int32_t>();
    h.host = in.get_string();
    return h;
}

}  // namespace bsdf::detail
