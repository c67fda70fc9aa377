// Full-resolution grids: allocation with a memory check, rttree_reduce's input
// formats (spec/rttree-reduce.md §3; the ASCII reader is grid_ascii.cpp) and
// reciprocity averaging (§4).
#include <libreduce/tree/grid.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "grid_ascii.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

static float* allocate(std::size_t count) {
    const std::size_t bytes = count * sizeof(float);
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (p == MAP_FAILED) return nullptr;
    if (bytes >= (std::size_t(8) << 20)) madvise(p, bytes, MADV_HUGEPAGE);
    return static_cast<float*>(p);
}

std::uint64_t Grid::bytes_needed(int rank, int log2_res) {
    if ((rank != 3 && rank != 4) || log2_res < 0 || log2_res > 30) return 0;
    const unsigned bits = unsigned(rank * log2_res) - (rank == 3 ? 1u : 0u);
    if (bits + 2 >= 64) return 0;
    return std::uint64_t(4) << bits;
}

static std::string human_bytes(double b) {
    const char* unit[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
    int u = 0;
    while (b >= 1024 && u < 6) { b /= 1024; ++u; }
    char s[32];
    std::snprintf(s, sizeof s, "%.4g %s", b, unit[u]);
    return s;
}

Grid::Grid(int rank, int log2_res) : rank_(rank), log2_(log2_res) {
    if (rank != 3 && rank != 4) throw UsageError("tensor rank must be 3 or 4, not " + std::to_string(rank));
    const int max_log2 = rank == 4 ? kMaxLog2Rank4 : kMaxLog2Rank3;
    if (log2_res < kMinLog2 || log2_res > max_log2)
        throw UsageError("grid log2 resolution " + std::to_string(log2_res) + " out of range [" +
                         std::to_string(kMinLog2) + ", " + std::to_string(max_log2) + "] for rank " +
                         std::to_string(rank));
    const std::uint64_t need = bytes_needed(rank, log2_res);
    const double phys = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
    if (need == 0 || double(need) > phys)
        throw UsageError("a rank-" + std::to_string(rank) + " grid of " + std::to_string(1L << log2_res) +
                         "^" + std::to_string(rank) + " values needs " + human_bytes(double(need)) +
                         ", more than this machine's " + human_bytes(phys) + " of memory");
    size_ = need / 4;
    data_ = allocate(size_);
    if (!data_) throw UsageError("cannot allocate " + human_bytes(double(need)) + " for the grid");
}

Grid::Grid(const Grid& o) : rank_(o.rank_), log2_(o.log2_), size_(o.size_) {
    if (size_) {
        data_ = allocate(size_);
        if (!data_) throw std::bad_alloc();
        std::memcpy(data_, o.data_, size_ * sizeof(float));
    }
}

Grid& Grid::operator=(const Grid& o) {
    if (this != &o) {
        Grid tmp(o);
        swap(tmp);
    }
    return *this;
}

Grid::~Grid() {
    if (data_ && owned_) munmap(data_, size_ * sizeof(float));
}

Grid Grid::view(int rank, int log2_res, const float* data) {
    Grid g;
    const std::uint64_t need = bytes_needed(rank, log2_res);
    if (need == 0 || log2_res < kMinLog2) throw UsageError("a view of an impossible grid shape");
    g.rank_ = rank;
    g.log2_ = log2_res;
    g.size_ = need / 4;
    g.data_ = const_cast<float*>(data);  // never written through: read_only_
    g.read_only_ = true;
    g.owned_ = false;
    return g;
}

bool Grid::map_file(int fd, long offset) {
    struct stat st;
    if (fd < 0 || offset < 0 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return false;
    const long page = sysconf(_SC_PAGESIZE);
    const std::size_t bytes = size_ * sizeof(float);
    if (offset % page != 0 || std::uint64_t(st.st_size) < std::uint64_t(offset) + bytes || bytes == 0) return false;
    void* p = mmap(nullptr, bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, offset);
    if (p == MAP_FAILED) return false;
    if (data_ && owned_) munmap(data_, bytes);
    data_ = static_cast<float*>(p);
    read_only_ = true;
    owned_ = true;
    return true;
}

void Grid::make_writable() {
    if (!read_only_) return;
    if (!owned_) {  // a view: copy into memory of our own
        float* p = allocate(size_);
        if (!p) throw std::bad_alloc();
        std::memcpy(p, data_, size_ * sizeof(float));
        data_ = p;
        owned_ = true;
        read_only_ = false;
        return;
    }
    // A private file mapping: writes go to copy-on-write pages, never to the file.
    if (mprotect(data_, size_ * sizeof(float), PROT_READ | PROT_WRITE) != 0)
        throw std::runtime_error("cannot make the grid writable");
    read_only_ = false;
}

namespace {

// NaN / infinity / negative scan of float values (1-based positions).
struct BinaryScan {
    std::size_t nan = 0, neg = 0, first_nan = 0, first_neg = 0, first_inf = 0;
    bool inf = false;
};

BinaryScan scan_floats(const float* v, std::size_t n, std::size_t offset) {
    // Parallel over blocks; block results combined in order, so the "first"
    // positions are the first in the input whatever the thread count.
    constexpr std::size_t kBlock = 1 << 16;
    const std::size_t nb = (n + kBlock - 1) / kBlock;
    std::vector<BinaryScan> part(nb);
    tbb::parallel_for(std::size_t(0), nb, [&](std::size_t b) {
        BinaryScan& r = part[b];
        const std::size_t lo = b * kBlock, hi = std::min(n, lo + kBlock);
        // Branch-free test first (vectorises); the slow loop only for bad blocks.
        // -0 counts as "bad" here and is let through below: it is not < 0.
        unsigned bad = 0;
        for (std::size_t k = lo; k < hi; ++k) bad |= unsigned(!(v[k] >= 0 && v[k] <= std::numeric_limits<float>::max()));
        if (!bad) return;
        for (std::size_t k = lo; k < hi; ++k) {
            const float x = v[k];
            if (x >= 0 && x <= std::numeric_limits<float>::max()) continue;
            if (std::isnan(x)) {
                if (r.nan++ == 0) r.first_nan = offset + k + 1;
            } else if (std::isinf(x)) {
                if (!r.inf) { r.inf = true; r.first_inf = offset + k + 1; }
            } else if (x < 0) {
                if (r.neg++ == 0) r.first_neg = offset + k + 1;
            }
        }
    });
    BinaryScan all;
    for (const BinaryScan& r : part) {
        if (r.nan && !all.nan) all.first_nan = r.first_nan;
        if (r.neg && !all.neg) all.first_neg = r.first_neg;
        if (r.inf && !all.inf) { all.inf = true; all.first_inf = r.first_inf; }
        all.nan += r.nan;
        all.neg += r.neg;
    }
    return all;
}

// Adds a scan to the report. Throws for the first problem in input order that
// is an error: an infinite value always, a NaN or negative value when strict.
void note(GridReadReport& rep, const BinaryScan& s, const std::string& source, bool strict) {
    const std::size_t none = std::numeric_limits<std::size_t>::max();
    const std::size_t inf_at = s.inf ? s.first_inf : none;
    const std::size_t nan_at = strict && s.nan ? s.first_nan : none;
    const std::size_t neg_at = strict && s.neg ? s.first_neg : none;
    const std::size_t first = std::min({inf_at, nan_at, neg_at});
    if (first != none) {
        const char* what = first == inf_at ? " is infinite or too large for a float" : (first == nan_at ? " is NaN" : " is negative");
        throw InputError(FileLoc{source, 0}, "value " + std::to_string(first) + what);
    }
    if (s.nan && !rep.nan_count) rep.first_nan_index = s.first_nan;
    if (s.neg && !rep.negative_count) rep.first_negative_index = s.first_neg;
    rep.nan_count += s.nan;
    rep.negative_count += s.neg;
}

void clamp_invalid(float* v, std::size_t n) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 16), [&](const auto& r) {
        for (std::size_t k = r.begin(); k < r.end(); ++k)
            if (!(v[k] >= 0)) v[k] = 0;  // NaN and negative (-0 stays, as in Radiance)
    });
}

GridReadReport read_binary(std::FILE* in, const std::string& source, GridFormat format, Grid& grid,
                           const GridReadOptions& opt) {
    GridReadReport rep;
    const std::size_t total = grid.size();
    const std::size_t width = format == GridFormat::Float ? 4 : 8;

    // A regular file of floats is mapped instead of read: its pages are in the
    // page cache already, so no fresh memory is touched (copy-on-write only where
    // a value has to be changed).
    if (format == GridFormat::Float && grid.map_file(fileno(in), std::ftell(in))) {
        if (opt.check_values) {
            const BinaryScan s = scan_floats(static_cast<const Grid&>(grid).data(), total, 0);
            note(rep, s, source, opt.strict);
            if (s.nan || s.neg) clamp_invalid(grid.data(), total);
        } else {
            rep.values_checked = false;
        }
        struct stat st;
        const long pos = std::ftell(in);
        if (fstat(fileno(in), &st) == 0 && std::uint64_t(st.st_size) > std::uint64_t(pos) + total * 4)
            rep.data_past_end = true;
        return rep;
    }

    float* out = grid.data();
    std::size_t filled = 0;
    std::vector<double> dbuf(format == GridFormat::Double ? (std::size_t(1) << 20) : 0);
    constexpr std::size_t kBlock = std::size_t(1) << 20;  // values per read
    while (filled < total) {
        const std::size_t want = std::min(kBlock, total - filled);
        std::size_t got;
        if (format == GridFormat::Float) {
            got = std::fread(out + filled, 4, want, in);
        } else {
            // Converted first, as the reference does: a double above FLT_MAX
            // becomes infinite (an error), a tiny negative one becomes -0.
            got = std::fread(dbuf.data(), 8, want, in);
            for (std::size_t k = 0; k < got; ++k) out[filled + k] = float(dbuf[k]);
        }
        note(rep, scan_floats(out + filled, got, filled), source, opt.strict);
        clamp_invalid(out + filled, got);
        filled += got;
        if (got < want) {
            if (std::ferror(in)) throw InputError(FileLoc{source, 0}, std::string("read error: ") + std::strerror(errno));
            throw InputError(FileLoc{source, 0},
                             "unexpected end of binary data after " + std::to_string(filled) + " values (" +
                                 std::to_string(filled * width) + " bytes); expected " + std::to_string(total) +
                                 " values of " + std::to_string(width) + " bytes");
        }
    }
    if (std::fgetc(in) != EOF) rep.data_past_end = true;
    return rep;
}

}  // namespace

GridReadReport read_grid(std::FILE* in, const std::string& source, GridFormat format, Grid& grid,
                         const GridReadOptions& options) {
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    return arena.execute([&] {
        return format == GridFormat::Ascii ? read_ascii(in, source, grid, options.strict)
                                           : read_binary(in, source, format, grid, options);
    });
}

GridReadReport check_grid_values(Grid& grid, const std::string& source, bool strict) {
    GridReadReport rep;
    const BinaryScan s = scan_floats(static_cast<const Grid&>(grid).data(), grid.size(), 0);
    note(rep, s, source, strict);
    if (s.nan || s.neg) clamp_invalid(grid.data(), grid.size());
    return rep;
}

void write_grid(std::FILE* out, GridFormat format, const Grid& grid) {
    const float* v = grid.data();
    const std::size_t n = grid.size();
    if (format == GridFormat::Float) {
        std::fwrite(v, 4, n, out);
    } else if (format == GridFormat::Double) {
        std::vector<double> d(1 << 16);
        for (std::size_t i = 0; i < n; i += d.size()) {
            const std::size_t m = std::min(d.size(), n - i);
            for (std::size_t k = 0; k < m; ++k) d[k] = v[i + k];
            std::fwrite(d.data(), 8, m, out);
        }
    } else {
        // Shortest text that reads back as the same float.
        std::string line;
        char tmp[32];
        for (std::size_t i = 0; i < n; ++i) {
            auto [p, ec] = std::to_chars(tmp, tmp + sizeof tmp, v[i]);
            line.append(tmp, p);
            line.push_back('\n');
            if (line.size() > (1 << 16)) { std::fwrite(line.data(), 1, line.size(), out); line.clear(); }
        }
        std::fwrite(line.data(), 1, line.size(), out);
    }
}

void reciprocity_average(Grid& grid) {
    const int S = grid.res();
    auto rev = [S](int k) { return S - 1 - k; };
    grid.data();  // copy-on-write of a mapped grid happens here, not inside the loops
    if (grid.rank() == 3) {
        tbb::parallel_for(0, S / 2, [&](int ix) {
            for (int ox = 0; ox < S; ++ox)
                for (int oy = 0; oy < S / 2; ++oy) {
                    const int c1[4] = {ix, ox, oy, 0};
                    int c2[4];
                    reciprocal_cell(3, S, c1, c2);
                    const float a = grid.at(c1), b = grid.at(c2);
                    grid.ref(c1) = grid.ref(c2) = 0.5f * (a + b);
                }
        });
        return;
    }
    // f(I, O) = f(rev(O), rev(I)). The pairs are disjoint (the map is an
    // involution), so each incident row can be processed independently.
    tbb::parallel_for(0, S, [&](int ix) {
        for (int iy = 0; iy < S; ++iy) {
            const long L = long(ix) * S + iy;
            for (int ox = 0; ox < S; ++ox)
                for (int oy = 0; oy < S; ++oy) {
                    if (long(ox) * S + oy >= L) break;
                    const int c1[4] = {rev(ix), rev(iy), ox, oy};
                    int c2[4];
                    reciprocal_cell(4, S, c1, c2);
                    const float a = grid.at(c1), b = grid.at(c2);
                    grid.ref(c1) = grid.ref(c2) = 0.5f * (a + b);
                }
        }
    });
}

}  // namespace bsdf
