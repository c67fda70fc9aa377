// Tensor-tree text: Radiance's reducer layout (spec/rttree-reduce.md §7) and a
// tolerant parser for any valid encoding (spec/tensor-tree.md §5.1).
#include <libreduce/tree_text.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace bsdf {

namespace {

// printf("%.7f") of a float in [0.001, 10). A float has 24 significant bits and
// 10^7 = 2^7 * 78125 adds 17, so v * 1e7 is exact in double; rounding it to an
// integer half-to-even is then exactly what printf does with the binary value.
inline char* fmt_fixed7(char* p, float v) {
    const auto n = static_cast<std::uint64_t>(std::nearbyint(double(v) * 1e7));
    std::uint64_t ip = n / 10000000, fp = n % 10000000;
    if (ip >= 10) *p++ = char('0' + ip / 10);
    *p++ = char('0' + ip % 10);
    *p++ = '.';
    for (int k = 6; k >= 0; --k) {
        p[k] = char('0' + fp % 10);
        fp /= 10;
    }
    return p + 7;
}

// printf("%.7f") for 0.001 <= v < 10, printf("%.3e") otherwise (§7 fmt).
inline char* fmt_grid_value(char* p, char* end, float v) {
    const double d = v;
    if (d >= 0.001 && d < 10.0) return fmt_fixed7(p, v);
    return std::to_chars(p, end, d, std::chars_format::scientific, 3).ptr;
}

class Sink {
public:
    // Writes to the file through a buffer, or appends straight to the string.
    Sink(std::FILE* f, std::string* s) : file_(f), str_(s), buf_(s ? *s : own_) { own_.reserve(kFlush + 256); }
    ~Sink() { flush(); }
    void put(char c) { buf_.push_back(c); }
    void put(const char* s, std::size_t n) { buf_.append(s, n); }
    void spaces(int n) { buf_.append(std::size_t(n), ' '); }
    void value_grid(float v) {
        char tmp[48];
        tmp[0] = ' ';
        char* e = fmt_grid_value(tmp + 1, tmp + sizeof tmp, v);
        buf_.append(tmp, e);
        maybe_flush();
    }
    void value_single(float v) {
        char tmp[48];
        tmp[0] = ' ';
        char* e = std::to_chars(tmp + 1, tmp + sizeof tmp, double(v), std::chars_format::scientific, 6).ptr;
        buf_.append(tmp, e);
    }
    void maybe_flush() {
        if (file_ && buf_.size() >= kFlush) flush();
    }
    void flush() {
        if (!file_ || buf_.empty()) return;
        std::fwrite(buf_.data(), 1, buf_.size(), file_);
        buf_.clear();
    }

private:
    static constexpr std::size_t kFlush = 1 << 16;
    std::FILE* file_;
    std::string* str_;
    std::string own_;
    std::string& buf_;
};

void emit(const TensorTree& t, const TensorTree::Node& node, int depth, Sink& out) {
    out.spaces(4 * depth);
    out.put('{');
    if (node.is_branch()) {
        out.put('\n');
        for (int c = 0; c < t.fanout(); ++c) emit(t, t.nodes()[node.first + c], depth + 1, out);
        out.spaces(4 * depth);
        out.put("}\n", 2);
    } else if (node.log2_res == 0) {
        out.value_single(t.values()[node.first]);
        out.put(" }\n", 3);
    } else {
        const std::size_t cnt = std::size_t(1) << (std::size_t(node.log2_res) * t.rank());
        for (std::size_t k = 0; k < cnt; ++k) out.value_grid(t.values()[node.first + k]);
        out.put(" }\n", 3);
    }
    out.maybe_flush();
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; }

class Parser {
public:
    Parser(std::string_view text, int rank, const FileLoc& loc)
        : s_(text), rank_(rank), loc_(loc), line_(loc.line > 0 ? loc.line : 1) {}

    TensorTree parse() {
        if (rank_ != 3 && rank_ != 4) throw InputError(loc_, "tensor rank must be 3 or 4");
        TensorTree t(rank_);
        skip_ws();
        if (pos_ >= s_.size()) fail("empty tensor tree data");
        if (s_[pos_] != '{') fail("tensor tree must start with '{'");
        t.nodes().resize(1);
        node(t, 0, 0);
        skip_ws();
        if (pos_ < s_.size() && s_[pos_] == ',') { ++pos_; skip_ws(); }
        if (pos_ < s_.size()) fail("extra characters after the tensor tree");
        return t;
    }

private:
    [[noreturn]] void fail(const std::string& msg) const { throw InputError(FileLoc{loc_.file, line_}, msg); }

    void skip_ws() {
        while (pos_ < s_.size() && is_space(s_[pos_])) {
            line_ += (s_[pos_] == '\n');
            ++pos_;
        }
    }

    // At '{'. Fills t.nodes()[slot].
    void node(TensorTree& t, std::uint32_t slot, int depth) {
        if (depth > 40) fail("tensor tree nested too deeply");
        ++pos_;  // '{'
        skip_ws();
        if (pos_ >= s_.size()) fail("unexpected end of tensor tree (missing '}')");
        if (s_[pos_] == '{') {
            const int K = t.fanout();
            const std::uint32_t first = std::uint32_t(t.nodes().size());
            t.nodes().resize(t.nodes().size() + K);
            t.nodes()[slot].first = first;
            t.nodes()[slot].log2_res = -1;
            for (int c = 0; c < K; ++c) {
                skip_ws();
                if (pos_ >= s_.size()) fail("unexpected end of tensor tree (missing '}')");
                if (s_[pos_] != '{')
                    fail("branch has " + std::to_string(c) + " children; rank " + std::to_string(rank_) +
                         " needs " + std::to_string(K));
                node(t, first + c, depth + 1);
                skip_ws();
                if (pos_ < s_.size() && s_[pos_] == ',') ++pos_;
            }
            skip_ws();
            if (pos_ >= s_.size()) fail("unexpected end of tensor tree (missing '}')");
            if (s_[pos_] != '}')
                fail(s_[pos_] == '{' ? "branch has more than " + std::to_string(K) + " children"
                                     : "values mixed with child nodes in a branch");
            ++pos_;
            return;
        }
        // Leaf grid: values until '}'.
        const long start_line = line_;
        auto& values = t.values();
        const std::size_t first = values.size();
        for (;;) {
            skip_ws();
            if (pos_ >= s_.size()) fail("unexpected end of tensor tree (missing '}')");
            const char c = s_[pos_];
            if (c == '}') { ++pos_; break; }
            if (c == ',') { ++pos_; continue; }
            if (c == '{') fail("child node mixed with values in a leaf");
            std::size_t e = pos_;
            while (e < s_.size() && !is_space(s_[e]) && s_[e] != ',' && s_[e] != '}' && s_[e] != '{') ++e;
            const char* b = s_.data() + pos_;
            const char* en = s_.data() + e;
            if (*b == '+' && b + 1 != en) ++b;
            double v = 0;
            auto [ptr, ec] = std::from_chars(b, en, v);
            if (ec == std::errc::result_out_of_range && ptr == en) {
                v = std::strtod(std::string(b, en).c_str(), nullptr);
            } else if (ec != std::errc() || ptr != en) {
                std::string tok(s_.substr(pos_, std::min<std::size_t>(e - pos_, 40)));
                fail("'" + tok + "' is not a number");
            }
            if (!std::isfinite(v)) fail("value '" + std::string(s_.substr(pos_, e - pos_)) + "' is not finite");
            values.push_back(v < 0 ? 0.0f : float(v));
            pos_ = e;
        }
        const std::size_t cnt = values.size() - first;
        int k = 0;
        std::size_t expect = 1;
        while (expect < cnt && k < 10) { expect <<= rank_; ++k; }
        if (cnt == 0 || expect != cnt) {
            line_ = start_line;
            fail("leaf has " + std::to_string(cnt) + " values; a rank-" + std::to_string(rank_) +
                 " leaf needs 2^(" + std::to_string(rank_) + "k) values (1, " + std::to_string(1 << rank_) +
                 ", " + std::to_string(1 << (2 * rank_)) + ", ...)");
        }
        t.nodes()[slot].first = std::uint32_t(first);
        t.nodes()[slot].log2_res = std::int8_t(k);
    }

    std::string_view s_;
    int rank_;
    FileLoc loc_;
    long line_;
    std::size_t pos_ = 0;
};

}  // namespace

std::string encode_tree(const TensorTree& tree) {
    std::string s;
    {
        Sink sink(nullptr, &s);
        if (!tree.empty()) emit(tree, tree.nodes()[0], 0, sink);
    }
    return s;
}

void write_tree(std::FILE* out, const TensorTree& tree) {
    if (tree.empty()) return;
    const TensorTree::Node& root = tree.nodes()[0];
    if (!root.is_branch()) {
        Sink sink(out, nullptr);
        emit(tree, root, 0, sink);
        return;
    }
    // The root's children are formatted in parallel, a batch at a time (so the
    // text held in memory stays bounded), and written in order.
    std::fputs("{\n", out);
    const int K = tree.fanout();
    const int batch = std::max(2, tbb::this_task_arena::max_concurrency());
    std::vector<std::string> text(std::size_t(std::min(K, batch)));
    for (int c0 = 0; c0 < K; c0 += batch) {
        const int c1 = std::min(K, c0 + batch);
        tbb::parallel_for(c0, c1, [&](int c) {
            std::string& s = text[std::size_t(c - c0)];
            s.clear();
            Sink sink(nullptr, &s);
            emit(tree, tree.nodes()[root.first + c], 1, sink);
        });
        for (int c = c0; c < c1; ++c) {
            const std::string& s = text[std::size_t(c - c0)];
            std::fwrite(s.data(), 1, s.size(), out);
        }
    }
    std::fputs("}\n", out);
}

TensorTree decode_tree(std::string_view text, int rank, const FileLoc& loc) {
    return Parser(text, rank, loc).parse();
}

}  // namespace bsdf
