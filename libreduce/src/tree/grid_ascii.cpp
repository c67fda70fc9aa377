// rttree_reduce's ASCII grid input (spec/rttree-reduce.md §3), for grid.cpp.
//
// The text is streamed through a fixed-size buffer (it is never held whole: a
// 64^4 grid is ~150 MB of text) and each buffer is parsed in parallel: pieces
// split at white space are counted first, then parsed straight into the grid at
// their offsets. Every value lands at the same place whatever the thread count,
// and the first error in input order is the one reported.
#include "grid_ascii.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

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

}  // namespace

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

}  // namespace bsdf
