// Full-resolution grids: allocation with a memory check, rttree_reduce's input
// formats (spec/rttree-reduce.md §3) and reciprocity averaging (§4).
//
// ASCII input is streamed through a fixed-size buffer (the text is never held
// whole: a 64^4 grid is ~150 MB of text) and each buffer is parsed in parallel:
// pieces split at white space are counted first, then parsed straight into the
// grid at their offsets. Every value lands at the same place whatever the thread
// count, and the first error in input order is the one reported.
#include <libreduce/grid.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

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
    try {
        data_.assign(need / 4, 0.0f);
    } catch (const std::bad_alloc&) {
        throw UsageError("cannot allocate " + human_bytes(double(need)) + " for the grid");
    }
}

namespace {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; }

// Running record of NaN/negative values and the first bad token of one piece.
struct PieceResult {
    std::size_t nan = 0, neg = 0;
    std::size_t first_nan = 0, first_neg = 0;  // 1-based global value index
    long nan_line = 0, neg_line = 0;
    std::optional<InputError> error;
};

struct Piece {
    const char* begin;
    const char* end;
    std::size_t tokens = 0, newlines = 0;
    std::size_t first_value = 0;  // global index of the piece's first value
    long first_line = 0;          // line number at the piece's first byte
};

void count_piece(Piece& p) {
    std::size_t tokens = 0, lines = 0;
    bool prev_space = true;
    for (const char* c = p.begin; c != p.end; ++c) {
        const bool sp = is_space(*c);
        tokens += (!sp && prev_space);
        lines += (*c == '\n');
        prev_space = sp;
    }
    p.tokens = tokens;
    p.newlines = lines;
}

// Parses the piece's tokens into out[first_value ...], stopping after `limit`
// total values (the rest is past the end). Records the first problem.
void parse_piece(const Piece& p, float* out, std::size_t limit, const std::string& source, PieceResult& r) {
    std::size_t idx = p.first_value;
    long line = p.first_line;
    const char* c = p.begin;
    while (c != p.end && idx < limit) {
        if (is_space(*c)) {
            line += (*c == '\n');
            ++c;
            continue;
        }
        const char* tok = c;
        while (c != p.end && !is_space(*c)) ++c;
        const char* s = tok;
        if (*s == '+' && s + 1 != c) ++s;  // from_chars does not take a leading '+'
        float v = 0;
        auto [ptr, ec] = std::from_chars(s, c, v, std::chars_format::general);
        if (ec == std::errc::result_out_of_range && ptr == c) {
            // Below FLT_MIN or above FLT_MAX: strtof's answer is 0/denormal or inf.
            const std::string t(s, c);
            v = std::strtof(t.c_str(), nullptr);
        } else if (ec != std::errc() || ptr != c) {
            std::string t(tok, c);
            if (t.size() > 40) t = t.substr(0, 40) + "...";
            r.error.emplace(FileLoc{source, line},
                            "value " + std::to_string(idx + 1) + ": '" + t + "' is not a number");
            return;
        }
        if (std::isinf(v)) {
            r.error.emplace(FileLoc{source, line},
                            "value " + std::to_string(idx + 1) + ": '" + std::string(tok, c) + "' is infinite");
            return;
        }
        if (std::isnan(v)) {
            if (r.nan++ == 0) { r.first_nan = idx + 1; r.nan_line = line; }
            v = 0;
        } else if (v < 0) {
            if (r.neg++ == 0) { r.first_neg = idx + 1; r.neg_line = line; }
            v = 0;
        }
        out[idx++] = v;
    }
}

void merge(GridReadReport& rep, const PieceResult& r) {
    if (r.nan && rep.nan_count == 0) { rep.first_nan_index = r.first_nan; rep.first_nan_line = r.nan_line; }
    if (r.neg && rep.negative_count == 0) { rep.first_negative_index = r.first_neg; rep.first_negative_line = r.neg_line; }
    rep.nan_count += r.nan;
    rep.negative_count += r.neg;
}

constexpr std::size_t kChunk = std::size_t(8) << 20;

GridReadReport read_ascii(std::FILE* in, const std::string& source, Grid& grid) {
    GridReadReport rep;
    const std::size_t total = grid.size();
    float* out = grid.data();
    std::vector<char> buf(kChunk * 2);
    std::size_t carry = 0, filled = 0;
    long line = 1;
    bool eof = false;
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
            if (cut == 0) throw InputError(FileLoc{source, line}, "token longer than " + std::to_string(kChunk) + " bytes");
        }
        // Split [0, cut) into pieces at white space, count, then parse in parallel.
        const std::size_t npieces = std::max<std::size_t>(1, std::min<std::size_t>(64, cut / 65536));
        std::vector<Piece> pieces;
        const char* base = buf.data();
        const char* pos = base;
        for (std::size_t k = 1; k <= npieces; ++k) {
            const char* e = base + (k == npieces ? cut : std::max<std::size_t>(pos - base, cut * k / npieces));
            while (e < base + cut && !is_space(*e)) ++e;
            pieces.push_back({pos, e});
            pos = e;
        }
        tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) { count_piece(pieces[k]); });
        std::size_t tokens = 0, lines = 0;
        for (Piece& p : pieces) {
            p.first_value = filled + tokens;
            p.first_line = line + long(lines);
            tokens += p.tokens;
            lines += p.newlines;
        }
        std::vector<PieceResult> results(pieces.size());
        tbb::parallel_for(std::size_t(0), pieces.size(), [&](std::size_t k) {
            if (pieces[k].first_value < total) parse_piece(pieces[k], out, total, source, results[k]);
        });
        for (const PieceResult& r : results) {
            if (r.error) throw *r.error;
            merge(rep, r);
        }
        if (filled + tokens > total) {
            rep.data_past_end = true;
            // Line of the first value past the end, for the message.
            for (const Piece& p : pieces) {
                if (p.first_value + p.tokens > total) {
                    std::size_t idx = p.first_value;
                    long ln = p.first_line;
                    bool prev_space = true;
                    for (const char* c = p.begin; c != p.end; ++c) {
                        const bool sp = is_space(*c);
                        if (!sp && prev_space && idx++ == total) break;
                        ln += (*c == '\n');
                        prev_space = sp;
                    }
                    rep.past_end_line = ln;
                    break;
                }
            }
            filled = total;
        } else {
            filled += tokens;
        }
        line += long(lines);
        std::memmove(buf.data(), buf.data() + cut, len - cut);
        carry = len - cut;
    }
    if (filled < total)
        throw InputError(FileLoc{source, line}, "unexpected end of data after " + std::to_string(filled) +
                                                    " values; expected " + std::to_string(total) +
                                                    " for this rank and resolution");
    if (!rep.data_past_end) {
        // Anything but white space after the last value (rest of the buffer, then the stream).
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
    return rep;
}

template <class T>
void scan_binary(const T* v, std::size_t n, std::size_t offset, const std::string& source, PieceResult& r) {
    for (std::size_t k = 0; k < n; ++k) {
        const T x = v[k];
        if (std::isnan(x)) {
            if (r.nan++ == 0) r.first_nan = offset + k + 1;
        } else if (std::isinf(x)) {
            if (!r.error) r.error.emplace(FileLoc{source, 0}, "value " + std::to_string(offset + k + 1) + " is infinite");
        } else if (x < 0) {
            if (r.neg++ == 0) r.first_neg = offset + k + 1;
        }
    }
}

GridReadReport read_binary(std::FILE* in, const std::string& source, GridFormat format, Grid& grid) {
    GridReadReport rep;
    const std::size_t total = grid.size();
    float* out = grid.data();
    const std::size_t width = format == GridFormat::Float ? 4 : 8;
    std::size_t filled = 0;
    std::vector<double> dbuf(format == GridFormat::Double ? (std::size_t(1) << 20) : 0);
    constexpr std::size_t kBlock = std::size_t(1) << 20;  // values per block
    std::vector<PieceResult> results;
    while (filled < total) {
        const std::size_t want = std::min(kBlock, total - filled);
        std::size_t got;
        if (format == GridFormat::Float) {
            got = std::fread(out + filled, 4, want, in);
        } else {
            got = std::fread(dbuf.data(), 8, want, in);
        }
        PieceResult r;
        if (format == GridFormat::Float) {
            scan_binary(out + filled, got, filled, source, r);
        } else {
            scan_binary(dbuf.data(), got, filled, source, r);
            for (std::size_t k = 0; k < got; ++k) out[filled + k] = float(dbuf[k]);
        }
        if (r.error) throw *r.error;
        for (std::size_t k = 0; k < got; ++k) {
            float& x = out[filled + k];
            if (std::isnan(x) || x < 0) x = 0;
        }
        merge(rep, r);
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

GridReadReport read_grid(std::FILE* in, const std::string& source, GridFormat format, Grid& grid, int threads) {
    tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
    return arena.execute([&] {
        return format == GridFormat::Ascii ? read_ascii(in, source, grid) : read_binary(in, source, format, grid);
    });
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
    if (grid.rank() == 3) {
        tbb::parallel_for(0, S / 2, [&](int ix) {
            for (int ox = 0; ox < S; ++ox)
                for (int oy = 0; oy < S / 2; ++oy) {
                    const int c1[4] = {ix, ox, oy, 0}, c2[4] = {ix, ox, rev(oy), 0};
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
                    const int c1[4] = {rev(ix), rev(iy), ox, oy}, c2[4] = {rev(ox), rev(oy), ix, iy};
                    const float a = grid.at(c1), b = grid.at(c2);
                    grid.ref(c1) = grid.ref(c2) = 0.5f * (a + b);
                }
        }
    });
}

}  // namespace bsdf
