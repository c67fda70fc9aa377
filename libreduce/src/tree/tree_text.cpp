// Tensor-tree text: Radiance's reducer layout (spec/rttree-reduce.md §7) and a
// tolerant parser for any valid encoding (spec/tensor-tree.md §5.1).
#include <libreduce/tree/tree_text.h>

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
    Sink(std::FILE* f, std::string* s) : file_(f), buf_(s ? *s : own_) {
        if (!s) own_.reserve(kFlush + 256);
    }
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
    std::string own_;
    std::string& buf_;
};

enum class NodeKind { branch, single, grid };

// Sources of nodes for the printer: a stored tree, or a reduction read straight
// from its grid. Both give the same layout (rttree-reduce.md §7).
struct StoredSource {
    const TensorTree& t;
    using Ref = std::uint32_t;
    int fanout() const { return t.fanout(); }
    Ref root() const { return 0; }
    Ref child(Ref r, int c) const { return t.nodes()[r].first + std::uint32_t(c); }
    NodeKind kind(Ref r) const {
        const auto& nd = t.nodes()[r];
        return nd.is_branch() ? NodeKind::branch : (nd.log2_res == 0 ? NodeKind::single : NodeKind::grid);
    }
    float value(Ref r) const { return t.values()[t.nodes()[r].first]; }
    void grid_values(Ref r, Sink& out) const {
        const auto& nd = t.nodes()[r];
        const std::size_t cnt = std::size_t(1) << (std::size_t(nd.log2_res) * t.rank());
        for (std::size_t k = 0; k < cnt; ++k) out.value_grid(t.values()[nd.first + k]);
    }
};

struct ReductionSource {
    const Reduction& r;
    using Ref = Reduction::Box;
    int fanout() const { return 1 << r.rank(); }
    Ref root() const { return r.root(); }
    Ref child(const Ref& b, int c) const { return r.child(b, c); }
    NodeKind kind(const Ref& b) const {
        switch (r.kind(b)) {
        case Reduction::Kind::branch: return NodeKind::branch;
        case Reduction::Kind::leaf: return NodeKind::single;
        default: return NodeKind::grid;
        }
    }
    float value(const Ref& b) const { return r.mean(b); }
    void grid_values(const Ref& b, Sink& out) const {
        float v[16];
        r.block(b, v);
        for (int k = 0; k < fanout(); ++k) out.value_grid(v[k]);
    }
};

template <class Src>
void emit(const Src& src, const typename Src::Ref& ref, int depth, Sink& out) {
    out.spaces(4 * depth);
    out.put('{');
    const NodeKind kind = src.kind(ref);  // once: for a reduction it costs a pass over 2^R values
    if (kind == NodeKind::branch) {
        out.put('\n');
        for (int c = 0; c < src.fanout(); ++c) emit(src, src.child(ref, c), depth + 1, out);
        out.spaces(4 * depth);
        out.put("}\n", 2);
    } else if (kind == NodeKind::single) {
        out.value_single(src.value(ref));
        out.put(" }\n", 3);
    } else {
        src.grid_values(ref, out);
        out.put(" }\n", 3);
    }
    out.maybe_flush();
}

// The top three levels are laid out in order as literal braces and subtree jobs;
// the jobs are formatted in parallel a batch at a time (so the text held in
// memory stays small: up to 4096 subtrees of a rank-4 tree) and written in order.
template <class Src>
void write_parallel(std::FILE* out, const Src& src) {
    struct Item {
        std::string literal;
        typename Src::Ref ref{};
        int depth = -1;  // >= 0: a subtree to format
    };
    std::vector<Item> items;
    auto plan = [&](auto&& self, const typename Src::Ref& ref, int depth) -> void {
        if (depth < 3 && src.kind(ref) == NodeKind::branch) {
            items.push_back({std::string(std::size_t(4 * depth), ' ') + "{\n", {}, -1});
            for (int c = 0; c < src.fanout(); ++c) self(self, src.child(ref, c), depth + 1);
            items.push_back({std::string(std::size_t(4 * depth), ' ') + "}\n", {}, -1});
        } else {
            items.push_back({std::string(), ref, depth});
        }
    };
    plan(plan, src.root(), 0);
    const std::size_t batch = std::size_t(std::max(2, tbb::this_task_arena::max_concurrency())) * 8;
    std::vector<std::size_t> jobs;
    std::vector<std::string> text(batch);
    std::size_t next = 0;  // first item not yet written
    while (next < items.size()) {
        jobs.clear();
        std::size_t end = next;
        while (end < items.size() && jobs.size() < batch) {
            if (items[end].depth >= 0) jobs.push_back(end);
            ++end;
        }
        tbb::parallel_for(std::size_t(0), jobs.size(), [&](std::size_t j) {
            std::string& s = text[j];
            s.clear();
            Sink sink(nullptr, &s);
            emit(src, items[jobs[j]].ref, items[jobs[j]].depth, sink);
        });
        for (std::size_t i = next, j = 0; i < end; ++i) {
            const std::string& s = items[i].depth >= 0 ? text[j++] : items[i].literal;
            std::fwrite(s.data(), 1, s.size(), out);
        }
        next = end;
    }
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
            const float f = float(v);  // atof, then stored as float: 1e39 becomes inf
            if (!std::isfinite(f)) fail("value '" + std::string(s_.substr(pos_, e - pos_)) + "' is not finite");
            // A BSDF is never negative; -0 is zero.
            if (f < 0) fail("negative value " + std::string(s_.substr(pos_, e - pos_)) + " in tree");
            values.push_back(f);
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
    if (!tree.empty()) {
        Sink sink(nullptr, &s);
        const StoredSource src{tree};
        emit(src, src.root(), 0, sink);
    }
    return s;
}

void write_tree(std::FILE* out, const TensorTree& tree) {
    if (!tree.empty()) write_parallel(out, StoredSource{tree});
}

void write_reduced_tree(std::FILE* out, const Reduction& reduction) { write_parallel(out, ReductionSource{reduction}); }

TensorTree decode_tree(std::string_view text, int rank, const FileLoc& loc) {
    return Parser(text, rank, loc).parse();
}

char* format_grid_value(char* p, char* end, float v) { return fmt_grid_value(p, end, v); }

}  // namespace bsdf
