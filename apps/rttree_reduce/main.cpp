// rttree_reduce: full-resolution grid on stdin (or a file) -> tensor tree text on
// stdout, option-compatible with Radiance's tool (spec/rttree-reduce.md §1-2).
//
// Radiance options are single words recognised by their second character
// (-h, -a, -f{a|f|d}, -r R, -g G, -t P), so they are parsed here by hand rather
// than by CLI11, which would split "-ff". Additions: --threads N, --lenient
// (Radiance's treatment of NaN, negative and surplus values: warn and go on;
// without it those are errors), --help, and --variance FILE [--tolerance T]:
// the noise-aware rule (noise_reduce.h) instead of the percentile rule, with
// the variance of every cell read from FILE in the input's format and layout.
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <chrono>
#include <ctime>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <tbb/global_control.h>

#include <libreduce/tree/grid.h>
#include <libreduce/tree/noise_reduce.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>

namespace {

const char* kUsage = "Usage: rttree_reduce [-h][-a][-f{a|f|d}][-r {3|4}][-g log2grid][-t trim%] [input]";

struct Options {
    bool header = true;
    bool lenient = false;
    bool timing = false;
    bool stats = false;
    bsdf::GridFormat format = bsdf::GridFormat::Ascii;
    int rank = 4;
    int log2 = 4;
    bsdf::ReduceConfig reduce;
    bool percentile_given = false;  // -t
    std::string input;
    bool has_input = false;  // an empty name is a file that cannot be opened, not stdin
    // --variance: the noise-aware rule; --tolerance its allowed error increase.
    std::string variance;
    bool has_variance = false;
    bool tolerance_given = false;
    bsdf::NoiseReduceConfig noise;
};

struct Usage {
    std::string why;
};

// Failures of the system rather than of the input (a file that cannot be
// opened, memory): exit status 2, as Radiance's error(SYSTEM, ...).
struct SystemFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
};

bool parse_number(const char* s, double& v) {
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s, &end);
    return end != s && *end == '\0' && errno == 0;
}

bool parse_int(const char* s, int& v) {
    char* end = nullptr;
    errno = 0;
    const long x = std::strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || x < -1000000 || x > 1000000) return false;
    v = int(x);
    return true;
}

Options parse(int argc, char** argv) {
    Options o;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; ++i) {
        const std::string a = argv[i];
        auto value = [&](const char* what) -> const char* {
            if (i + 1 >= argc) throw Usage{std::string("option ") + a + " needs " + what};
            return argv[++i];
        };
        if (a == "--help") throw Usage{""};
        if (a == "--lenient") { o.lenient = true; continue; }
        if (a == "--timing") { o.timing = true; continue; }
        if (a == "--stats") { o.stats = true; continue; }
        if (a == "--threads") {
            if (!parse_int(value("a thread count"), o.reduce.threads) || o.reduce.threads < 0)
                throw Usage{std::string("bad thread count '") + argv[i] + "'"};
            continue;
        }
        if (a == "--variance") {
            o.variance = value("a file name");
            o.has_variance = true;
            continue;
        }
        if (a == "--tolerance") {
            const char* v = value("a tolerance");
            if (!parse_number(v, o.noise.tolerance) || !(o.noise.tolerance >= 0 && o.noise.tolerance <= 10))
                throw Usage{std::string("tolerance must be in [0, 10], not '") + v + "'"};
            o.tolerance_given = true;
            continue;
        }
        switch (a[1]) {
        case 'h': o.header = !o.header; break;
        case 'a': o.reduce.reciprocity_average = !o.reduce.reciprocity_average; break;
        case 'f':  // only the third character counts, as in Radiance (-ffloat is -ff)
            switch (a.size() > 2 ? a[2] : '\0') {
            case 'a': o.format = bsdf::GridFormat::Ascii; break;
            case 'f': o.format = bsdf::GridFormat::Float; break;
            case 'd': o.format = bsdf::GridFormat::Double; break;
            default: throw Usage{"bad format option " + a + " (use -fa, -ff or -fd)"};
            }
            break;
        case 'r':
            if (!parse_int(value("a rank"), o.rank) || (o.rank != 3 && o.rank != 4))
                throw Usage{std::string("tensor rank must be 3 or 4, not '") + argv[i] + "'"};
            break;
        case 'g': {
            const char* v = value("log2 of the grid resolution");
            if (!parse_int(v, o.log2)) throw Usage{std::string("bad -g value '") + v + "'"};
            break;
        }
        case 't': {
            const char* v = value("a percentile");
            if (!parse_number(v, o.reduce.percentile) || !(o.reduce.percentile >= 0 && o.reduce.percentile < 100))
                throw Usage{std::string("culling percentile must be in [0, 100), not '") + v + "'"};
            o.percentile_given = true;
            break;
        }
        default: throw Usage{"unknown option " + a};
        }
    }
    if (i < argc) {
        o.input = argv[i++];
        o.has_input = true;
    }
    if (i < argc) throw Usage{"more than one input file"};
    if (o.tolerance_given && !o.has_variance) throw Usage{"--tolerance needs --variance"};
    if (o.percentile_given && o.has_variance)
        throw Usage{"-t (the percentile rule) and --variance (the noise-aware rule) exclude each other"};
    o.noise.reciprocity_average = o.reduce.reciprocity_average;
    o.noise.threads = o.reduce.threads;
    o.noise.empty_floor = true;  // as genbsdf --reduce noise: a 0 of variance 0 is a cell nothing reached
    return o;
}

// A command-line word as Radiance's fputword writes it: quoted when it holds
// white space or a quote character, with the quote it does not contain.
std::string header_word(const std::string& w) {
    bool space = false;
    char quote = 0;
    for (char c : w) {
        if (std::isspace(static_cast<unsigned char>(c))) space = true;
        else if (c == '"') quote = '\'';
        else if (c == '\'') quote = '"';
    }
    if (!space && !quote) return w;
    if (!quote) quote = '"';
    return quote + w + quote;
}

std::string header(int argc, char** argv) {
    std::string h = "#?RADIANCE\n";
    for (int i = 0; i < argc; ++i) {
        if (i) h += ' ';
        h += header_word(argv[i]);
    }
    h += '\n';
    char buf[64];
    const std::time_t now = std::time(nullptr);
    std::tm lt{}, gt{};
    localtime_r(&now, &lt);
    gmtime_r(&now, &gt);
    std::strftime(buf, sizeof buf, "CAPDATE= %Y:%m:%d %H:%M:%S\n", &lt);
    h += buf;
    std::strftime(buf, sizeof buf, "GMT= %Y:%m:%d %H:%M:%S\n", &gt);
    h += buf;
    h += "FORMAT=ascii\n\n";
    return h;
}

// VmHWM of /proc/self/status, for --timing.
double peak_rss_mib() {
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (!f) return 0;
    char line[256];
    double kib = 0;
    while (std::fgets(line, sizeof line, f))
        if (std::strncmp(line, "VmHWM:", 6) == 0) kib = std::atof(line + 6);
    std::fclose(f);
    return kib / 1024;
}


// The help text (-h alone is the header toggle, so this is --help).
void print_help() {
    std::printf("%s\n"
                "Reduces a full-resolution BSDF grid to a tensor tree (Radiance's rttree_reduce).\n"
                "  -h          toggle the Radiance information header (on)\n"
                "  -a          toggle reciprocity averaging (off)\n"
                "  -fa|-ff|-fd input is ASCII, binary float or binary double (-fa)\n"
                "  -r 3|4      tensor rank (4)\n"
                "  -g G        log2 of the grid resolution, >= 2 (4)\n"
                "  -t P        culling percentile, 0 <= P < 100 (95)\n"
                "  --threads N worker threads (all cores; the output does not depend on it)\n"
                "  --lenient   warn about NaN, negative and surplus values and go on, as Radiance does\n"
                "  --timing    print the time of each phase on stderr\n"
                "  --stats     print the size of the tree on stderr\n"
                "  --variance FILE  the noise-aware rule instead of -t: merge where the expected error\n"
                "              of the merged value (its bias and noise, from the variances) is least;\n"
                "              FILE holds the variance of every value, in the input's format and layout;\n"
                "              a value 0 of variance 0 (a cell nothing reached) reads with its incident\n"
                "              row's median variance/value, squared\n"
                "  --tolerance T    the smallest such tree whose estimated RMS error is at most 1+T\n"
                "              times the least achievable (0.02)\n",
                kUsage);
}

// The empty grid of -r/-g; a grid that cannot fit in memory is a system failure.
bsdf::Grid make_grid(const Options& o) {
    if (o.log2 < 2) throw bsdf::UsageError("-g " + std::to_string(o.log2) + " is too small: log2 grid must be >= 2");
    const int max_log2 = o.rank == 4 ? bsdf::Grid::kMaxLog2Rank4 : bsdf::Grid::kMaxLog2Rank3;
    if (o.log2 > max_log2)
        throw bsdf::UsageError("-g " + std::to_string(o.log2) + " is out of range for rank " + std::to_string(o.rank) +
                               " (at most " + std::to_string(max_log2) + ")");
    try {
        return bsdf::Grid(o.rank, o.log2);  // refuses grids that cannot fit in memory
    } catch (const bsdf::UsageError& e) {
        throw SystemFailure(e.what());
    }
}

// --timing: the time and peak RSS of each phase on stderr.
class Laps {
public:
    explicit Laps(bool on) : on_(on), t0_(std::chrono::steady_clock::now()) {
        if (on_) std::fprintf(stderr, "rttree_reduce: start    peak RSS %.1f MiB\n", peak_rss_mib());
    }
    void lap(const char* what) {
        if (!on_) return;
        const auto t = std::chrono::steady_clock::now();
        std::fprintf(stderr, "rttree_reduce: %-8s %.4f s  peak RSS %.1f MiB\n", what,
                     std::chrono::duration<double>(t - t0_).count(), peak_rss_mib());
        t0_ = t;
    }

private:
    bool on_;
    std::chrono::steady_clock::time_point t0_;
};

// A named grid file.
std::FILE* open_file(const Options& o, const std::string& name) {
    std::FILE* in = std::fopen(name.c_str(), o.format == bsdf::GridFormat::Ascii ? "r" : "rb");
    if (!in) throw SystemFailure(name + ": cannot open: " + std::strerror(errno));
    return in;
}

// The input: the named file or stdin.
std::FILE* open_input(const Options& o, std::string& source) {
    source = "<stdin>";
    if (!o.has_input) return stdin;
    source = o.input;
    return open_file(o, o.input);
}

// Warns about what lenient reading let through, or refuses data past the end.
// `what` names the grid in the warnings ("" for the input, whose warnings are
// Radiance's).
void warn_report(const Options& o, const bsdf::Grid& grid, const std::string& source, const bsdf::GridReadReport& rep,
                 const std::string& what = "") {
    if (rep.nan_count)
        std::fprintf(stderr, "rttree_reduce: warning: %s%zu NaN values set to 0\n", what.c_str(), rep.nan_count);
    if (rep.negative_count)
        std::fprintf(stderr, "rttree_reduce: warning: %s%zu negative values set to 0\n", what.c_str(),
                     rep.negative_count);
    if (rep.data_past_end) {
        std::string where = source;
        if (rep.past_end_line > 0) where += ":" + std::to_string(rep.past_end_line);
        const std::string more = "more than the " + std::to_string(grid.size()) + " values expected for -r " +
                                 std::to_string(o.rank) + " -g " + std::to_string(o.log2);
        if (!o.lenient) throw bsdf::InputError(where + ": " + more);
        std::fprintf(stderr, "rttree_reduce: warning: %s: data past end of expected input (%s)\n", where.c_str(),
                     more.c_str());
    }
}

// After reading: a mapped float file is validated by the reduction's own pass
// over the data, and only a grid found to hold bad values is scanned again, for
// the report. Averaging (-a) changes the grid before that pass, so it needs the
// values checked while reading (GridReadOptions::check_values). Warns about what
// lenient reading let through; sets `reduction` when it was made.
void check_report(const Options& o, bsdf::Grid& grid, const std::string& source, bsdf::GridReadReport rep,
                  std::optional<bsdf::Reduction>& reduction) {
    if (!rep.values_checked) {
        reduction.emplace(grid, o.reduce);
        if (reduction->has_invalid_values()) {
            reduction.reset();
            const bsdf::GridReadReport checked = bsdf::check_grid_values(grid, source, !o.lenient);
            rep.nan_count = checked.nan_count;
            rep.negative_count = checked.negative_count;
        }
    }
    warn_report(o, grid, source, rep);
}

// --stats: the size of the tree against the grid.
void print_stats(const bsdf::Reduction& reduction, const Options& o) {
    std::size_t branches = 0, leaves = 0, values = 0;
    int finest = 0;
    auto walk = [&](auto&& self, const bsdf::Reduction::Box& b, int depth) -> void {
        switch (reduction.kind(b)) {
        case bsdf::Reduction::Kind::branch:
            ++branches;
            for (int c = 0; c < (1 << o.rank); ++c) self(self, reduction.child(b, c), depth + 1);
            break;
        case bsdf::Reduction::Kind::leaf: ++leaves; ++values; finest = std::max(finest, depth); break;
        case bsdf::Reduction::Kind::block: ++leaves; values += std::size_t(1) << o.rank; finest = o.log2; break;
        }
    };
    walk(walk, reduction.root(), 0);
    const double n_in = double(std::size_t(1) << (std::size_t(o.log2) * o.rank));
    std::fprintf(stderr,
                 "rttree_reduce: %.0f grid values -> %zu leaf values in %zu leaves and %zu branches "
                 "(%.2f%% of the grid); smallest cell 1/%d\n",
                 n_in, values, leaves, branches, 100.0 * double(values) / n_in, 1 << finest);
}

// Flushes stdout and reports a failed write; the exit status.
int finish_output(Laps& laps) {
    const bool bad = std::fflush(stdout) != 0 || std::ferror(stdout);
    laps.lap("write");
    if (bad) {
        std::fprintf(stderr, "rttree_reduce: error: writing standard output: %s\n", std::strerror(errno));
        return 1;
    }
    return 0;
}

// --variance: both grids read and checked alike, the noise-aware reduction,
// the stored tree printed.
int run_noise(const Options& o, int argc, char** argv) {
    bsdf::Grid grid = make_grid(o);
    bsdf::Grid variances = make_grid(o);
    std::string source;
    std::FILE* in = open_input(o, source);
    std::FILE* vin = open_file(o, o.variance);
    Laps laps(o.timing);
    bsdf::GridReadOptions ropt;
    ropt.threads = o.reduce.threads;
    ropt.strict = !o.lenient;
    const bsdf::GridReadReport rep = bsdf::read_grid(in, source, o.format, grid, ropt);
    if (in != stdin) std::fclose(in);
    warn_report(o, grid, source, rep);
    const bsdf::GridReadReport vrep = bsdf::read_grid(vin, o.variance, o.format, variances, ropt);
    std::fclose(vin);
    warn_report(o, variances, o.variance, vrep, o.variance + ": ");
    laps.lap("read");
    const bsdf::NoiseTree tree = bsdf::reduce_noise_aware(grid, variances, o.noise);
    laps.lap("reduce");
    if (o.header) {
        const std::string h = header(argc, argv);
        std::fwrite(h.data(), 1, h.size(), stdout);
    }
    bsdf::write_tree(stdout, tree.tree);
    if (o.stats) {
        const double n_in = double(std::size_t(1) << (std::size_t(o.log2) * o.rank));
        std::fprintf(stderr,
                     "rttree_reduce: %.0f grid values -> %llu leaf values (%.2f%% of the grid, %llu zero); "
                     "leaf relative RMS error %.4g\n",
                     n_in, (unsigned long long)tree.leaves, 100.0 * double(tree.leaves) / n_in,
                     (unsigned long long)tree.zero_values, tree.leaf_rel_rms);
    }
    return finish_output(laps);
}

// Read, reduce, write; the exit status. The phases --timing reports: read (the
// file into the grid), reduce (checks and the reduction), write.
int run(const Options& o, int argc, char** argv) {
    if (o.has_variance) return run_noise(o, argc, argv);
    bsdf::Grid grid = make_grid(o);
    std::string source;
    std::FILE* in = open_input(o, source);
    Laps laps(o.timing);
    bsdf::GridReadOptions ropt;
    ropt.threads = o.reduce.threads;
    ropt.strict = !o.lenient;
    ropt.check_values = o.reduce.reciprocity_average;
    const bsdf::GridReadReport rep = bsdf::read_grid(in, source, o.format, grid, ropt);
    if (in != stdin) std::fclose(in);
    laps.lap("read");
    std::optional<bsdf::Reduction> reduction;
    check_report(o, grid, source, rep, reduction);
    // The tree is printed straight from the grid and its statistics (the same
    // text as storing it first), so memory stays close to the grid's size.
    if (!reduction) reduction.emplace(grid, o.reduce);
    laps.lap("reduce");
    if (o.header) {
        const std::string h = header(argc, argv);
        std::fwrite(h.data(), 1, h.size(), stdout);
    }
    bsdf::write_reduced_tree(stdout, *reduction);
    if (o.stats) print_stats(*reduction, o);
    return finish_output(laps);
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    try {
        o = parse(argc, argv);
    } catch (const Usage& u) {
        if (u.why.empty()) {
            print_help();
            return 0;
        }
        std::fprintf(stderr, "rttree_reduce: error: %s (%s)\n", u.why.c_str(), kUsage);
        return 1;
    }
    std::unique_ptr<tbb::global_control> threads;
    if (o.reduce.threads > 0)
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                        std::size_t(o.reduce.threads));
    try {
        return run(o, argc, argv);
    } catch (const SystemFailure& e) {
        std::fprintf(stderr, "rttree_reduce: error: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "rttree_reduce: error: %s\n", e.what());
        return 1;
    }
}
