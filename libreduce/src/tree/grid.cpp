// Full-resolution grids: allocation with a memory check, rttree_reduce's input
// formats (spec/rttree-reduce.md §3) and reciprocity averaging (§4).
//
// ASCII input is streamed through a fixed-size buffer (the text is never held
// whole: a 64^4 grid is ~150 MB of text) and each buffer is parsed in parallel:
// pieces split at white space are counted first, then parsed straight into the
// grid at their offsets. Every value lands at the same place whatever the thread
// count, and the first error in input order is the one reported.
#include <libreduce/tree/grid.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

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

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; }

// Running record of NaN/negative values and the first bad token of one piece.
// Lines are counted from the piece's first byte (0 = its first line) and the
// value indices from its first value, until the pieces are put in order.
struct PieceResult {
    std::size_t nan = 0, neg = 0;
    std::size_t first_nan = 0, first_neg = 0;
    long nan_line = 0, neg_line = 0;
    std::size_t newlines = 0;
    std::optional<std::pair<long, std::string>> error;  // local line, message
    std::size_t error_index = 0;
    std::vector<float> values;  // capacity kept from chunk to chunk
    void reset() {
        nan = neg = first_nan = first_neg = newlines = error_index = 0;
        nan_line = neg_line = 0;
        error.reset();
        values.clear();
    }
};

inline bool is_digit(char c) { return c >= '0' && c <= '9'; }

constexpr std::size_t kChunk = std::size_t(1) << 20;  // ASCII read buffer
constexpr std::size_t kMaxWord = 4096;                // longest word accepted

constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                             1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// Correctly rounded decimal -> float for the common case (Clinger's fast path in
// double, then to float). The double result can differ from direct rounding to
// float only when it falls exactly on a float midpoint, which is detected and
// left to the general parser, as are long mantissas, large exponents, values
// outside the normal float range and non-numeric words. Returns false then.
inline bool parse_fast(const char* p, const char* end, float& out, const char*& stop) {
    bool neg = false;
    if (p != end && (*p == '-' || *p == '+')) { neg = *p == '-'; ++p; }
    std::uint64_t m = 0;
    int sig = 0, exp10 = 0;
    bool any = false;
    while (p != end && is_digit(*p)) {
        any = true;
        if (m || *p != '0') {
            if (++sig > 19) return false;
            m = m * 10 + unsigned(*p - '0');
        }
        ++p;
    }
    if (p != end && *p == '.') {
        ++p;
        while (p != end && is_digit(*p)) {
            any = true;
            if (m || *p != '0') {
                if (++sig > 19) return false;
                m = m * 10 + unsigned(*p - '0');
            }
            --exp10;
            ++p;
        }
    }
    if (!any) return false;
    if (p != end && (*p == 'e' || *p == 'E')) {
        ++p;
        bool eneg = false;
        if (p != end && (*p == '-' || *p == '+')) { eneg = *p == '-'; ++p; }
        if (p == end || !is_digit(*p)) return false;
        int e = 0;
        while (p != end && is_digit(*p)) {
            if (e > 10000) return false;
            e = e * 10 + (*p - '0');
            ++p;
        }
        exp10 += eneg ? -e : e;
    }
    if (p != end && !is_space(*p)) return false;
    stop = p;
    if (m == 0) { out = neg ? -0.0f : 0.0f; return true; }
    if (m >= (std::uint64_t(1) << 53) || exp10 < -22 || exp10 > 22) return false;
    double d = double(m);
    d = exp10 < 0 ? d / kPow10[-exp10] : d * kPow10[exp10];
    if (!(d >= double(std::numeric_limits<float>::min()) && d <= double(std::numeric_limits<float>::max()))) return false;
    std::uint64_t bits;
    std::memcpy(&bits, &d, 8);
    if ((bits & ((std::uint64_t(1) << 29) - 1)) == (std::uint64_t(1) << 28)) return false;
    out = neg ? -float(d) : float(d);
    return true;
}

// Parses the white-space separated words of [b, e) into r.values, at most
// `limit` of them (the rest of the piece is past the end of the grid). With
// `strict`, a NaN or negative value stops the piece like a bad word does.
void parse_piece(const char* b, const char* e, PieceResult& r, bool strict,
                 std::size_t limit = std::numeric_limits<std::size_t>::max()) {
    r.reset();
    r.values.reserve(std::min<std::size_t>(limit, std::size_t(e - b) / 8 + 16));
    long line = 0;
    const char* c = b;
    auto fail = [&](std::string msg) {
        r.error.emplace(line, std::move(msg));
        r.error_index = r.values.size();
    };
    for (;;) {
        while (c != e && is_space(*c)) { line += (*c == '\n'); ++c; }
        if (c == e || r.values.size() >= limit) break;
        float v;
        const char* stop;
        if (!parse_fast(c, e, v, stop)) {
            stop = c;
            while (stop != e && !is_space(*stop)) ++stop;
            if (std::size_t(stop - c) > kMaxWord) {
                fail(": a word longer than " + std::to_string(kMaxWord) + " characters");
                break;
            }
            const char* s = c;
            if (*s == '+' && s + 1 != stop) ++s;  // from_chars does not take a leading '+'
            auto [ptr, ec] = std::from_chars(s, stop, v, std::chars_format::general);
            if (ec == std::errc::result_out_of_range && ptr == stop) {
                v = std::strtof(std::string(s, stop).c_str(), nullptr);  // 0, denormal or inf, as strtof
            } else if (ec != std::errc() || ptr != stop) {
                std::string t(c, stop);
                if (t.size() > 40) t = t.substr(0, 40) + "...";
                fail(": '" + t + "' is not a number");
                break;
            }
            if (std::isinf(v)) {
                fail(": '" + std::string(c, stop) + "' is infinite or too large for a float");
                break;
            }
        }
        if (std::isnan(v)) {
            if (strict) { fail(" is NaN"); break; }
            if (r.nan++ == 0) { r.first_nan = r.values.size(); r.nan_line = line; }
            v = 0;
        } else if (v < 0) {
            if (strict) { fail(" is negative"); break; }
            if (r.neg++ == 0) { r.first_neg = r.values.size(); r.neg_line = line; }
            v = 0;
        }
        r.values.push_back(v);
        c = stop;
    }
    r.newlines = std::size_t(line) + std::size_t(std::count(c, e, '\n'));
}

// Line (relative to b) of the k-th word of [b, e).
long line_of_word(const char* b, const char* e, std::size_t k) {
    long line = 0;
    bool prev_space = true;
    for (const char* c = b; c != e; ++c) {
        const bool sp = is_space(*c);
        if (!sp && prev_space && k-- == 0) break;
        line += (*c == '\n');
        prev_space = sp;
    }
    return line;
}


// Splits [base, base + cut) at white space into pieces to parse in parallel
// (one piece for less than 64 KiB).
void split_pieces(const char* base, std::size_t cut, std::size_t npieces,
                  std::vector<std::pair<const char*, const char*>>& pieces) {
    pieces.clear();
    const std::size_t np = cut < 65536 ? 1 : npieces;
    const char* pos = base;
    for (std::size_t k = 1; k <= np; ++k) {
        const char* e = base + (k == np ? cut : std::max<std::size_t>(std::size_t(pos - base), cut * k / np));
        while (e < base + cut && !is_space(*e)) ++e;
        pieces.emplace_back(pos, e);
        pos = e;
    }
}

// After the last value: anything but white space in the rest of the buffer or
// of the stream is data past the end.
void check_trailing(std::FILE* in, std::vector<char>& buf, std::size_t carry, long& line, GridReadReport& rep) {
    auto scan = [&](const char* b, const char* e) {
        for (const char* c = b; c != e; ++c) {
            if (!is_space(*c)) { rep.data_past_end = true; rep.past_end_line = line; return true; }
            line += (*c == '\n');
        }
        return false;
    };
    if (!scan(buf.data(), buf.data() + carry)) {
        std::size_t got;
        while (!rep.data_past_end && (got = std::fread(buf.data(), 1, kChunk, in)) > 0)
            scan(buf.data(), buf.data() + got);
    }
}

GridReadReport read_ascii(std::FILE* in, const std::string& source, Grid& grid, bool strict) {
    GridReadReport rep;
    const std::size_t total = grid.size();
    float* out = grid.data();
    std::vector<char> buf(kChunk + kMaxWord);
    std::size_t carry = 0, filled = 0;
    long line = 1;
    bool eof = false;
    const std::size_t npieces = std::size_t(std::max(1, tbb::this_task_arena::max_concurrency())) * 4;
    std::vector<PieceResult> results(npieces);
    std::vector<std::pair<const char*, const char*>> pieces;
    while (!eof && filled < total && !rep.data_past_end) {
        const std::size_t got = std::fread(buf.data() + carry, 1, kChunk, in);
        if (got < kChunk) {
            if (std::ferror(in)) throw InputError(FileLoc{source, line}, std::string("read error: ") + std::strerror(errno));
            eof = true;
        }
        const std::size_t len = carry + got;
        std::size_t cut = len;
        if (!eof) {
            while (cut > 0 && !is_space(buf[cut - 1])) --cut;
            if (len - cut > kMaxWord || cut == 0)
                throw InputError(FileLoc{source, line}, "a word longer than " + std::to_string(kMaxWord) + " characters");
        }
        split_pieces(buf.data(), cut, npieces, pieces);
        tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) {
            parse_piece(pieces[k].first, pieces[k].second, results[k], strict);
        });
        // Put the pieces in input order: the first problem in the input wins.
        for (std::size_t k = 0; k < pieces.size() && !rep.data_past_end; ++k) {
            PieceResult& r = results[k];
            const std::size_t room = total - filled;
            const bool crosses = r.values.size() > room || (r.error && r.error_index >= room);
            if (crosses) {
                // The grid ends inside this piece: what follows its last value is
                // past the end and neither counted nor an error.
                parse_piece(pieces[k].first, pieces[k].second, r, strict, room);
            }
            if (r.error)
                throw InputError(FileLoc{source, line + r.error->first},
                                 "value " + std::to_string(filled + r.error_index + 1) + r.error->second);
            if (r.nan && rep.nan_count == 0) {
                rep.first_nan_index = filled + r.first_nan + 1;
                rep.first_nan_line = line + r.nan_line;
            }
            if (r.neg && rep.negative_count == 0) {
                rep.first_negative_index = filled + r.first_neg + 1;
                rep.first_negative_line = line + r.neg_line;
            }
            rep.nan_count += r.nan;
            rep.negative_count += r.neg;
            const std::size_t n = r.values.size();
            std::memcpy(out + filled, r.values.data(), n * sizeof(float));
            filled += n;
            if (crosses) {
                rep.data_past_end = true;
                rep.past_end_line = line + line_of_word(pieces[k].first, pieces[k].second, n);
                break;
            }
            line += long(r.newlines);
        }
        std::memmove(buf.data(), buf.data() + cut, len - cut);
        carry = len - cut;
    }
    if (filled < total)
        throw InputError(FileLoc{source, line}, "unexpected end of data after " + std::to_string(filled) +
                                                    " values; expected " + std::to_string(total) +
                                                    " for this rank and resolution");
    if (!rep.data_past_end) check_trailing(in, buf, carry, line, rep);
    return rep;
}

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
