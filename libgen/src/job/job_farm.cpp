// genbsdf --jobs FILE (job_farm.h).
#include <libgen/job/job_farm.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <libgen/generate/ranks.h>

#include <libgen/generate/generator.h>
#include <libreduce/core/error.h>

namespace bsdf::job {

std::vector<std::string> shell_words(const std::string& line, const FileLoc& loc) {
    std::vector<std::string> out;
    std::string w;
    bool in_word = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (c == ' ' || c == '\t' || c == '\r') {
            if (in_word) out.push_back(w);
            w.clear();
            in_word = false;
        } else if (c == '\'') {
            const std::size_t e = line.find('\'', i + 1);
            if (e == std::string::npos) throw InputError(loc, "unterminated ' quote");
            w += line.substr(i + 1, e - i - 1);
            i = e;
            in_word = true;
        } else if (c == '"') {
            std::size_t j = i + 1;
            for (; j < line.size() && line[j] != '"'; ++j) {
                if (line[j] == '\\' && j + 1 < line.size() &&
                    (line[j + 1] == '"' || line[j + 1] == '\\' || line[j + 1] == '$' || line[j + 1] == '`'))
                    ++j;
                w += line[j];
            }
            if (j >= line.size()) throw InputError(loc, "unterminated \" quote");
            i = j;
            in_word = true;
        } else if (c == '\\' && i + 1 < line.size()) {
            w += line[++i];
            in_word = true;
        } else {
            w += c;
            in_word = true;
        }
    }
    if (in_word) out.push_back(w);
    return out;
}

std::vector<FarmJob> read_jobs(const std::string& file) {
    std::ifstream in(file);
    if (!in) throw InputError(file + ": cannot open the jobs file");
    std::vector<FarmJob> jobs;
    std::map<std::string, int> outputs;  // -o -> the line that writes it
    std::string text;
    int n = 0;
    while (std::getline(in, text)) {
        ++n;
        const FileLoc loc{file, n};
        const std::size_t first = text.find_first_not_of(" \t\r");
        if (first == std::string::npos || text[first] == '#') continue;
        FarmJob j;
        j.line = n;
        try {
            j.args = shell_words(text, loc);
            if (!j.args.empty() && (j.args.front() == "genbsdf" || j.args.front() == "genBSDF"))
                j.args.erase(j.args.begin());
            for (const std::string& a : j.args)
                if (a == "--jobs") throw InputError(loc, "a job cannot run --jobs");
            std::vector<std::string> store{"genbsdf"};
            store.insert(store.end(), j.args.begin(), j.args.end());
            std::vector<char*> argv;
            for (std::string& s : store) argv.push_back(s.data());
            try {
                j.options = parse(int(argv.size()), argv.data());
            } catch (const Usage& u) {
                throw InputError(loc, u.why.empty() ? "--help is not a job" : u.why);
            }
            const Options& o = j.options;
            if (o.output.empty()) throw InputError(loc, "each job needs its own -o FILE (standard output is shared)");
            if (auto [it, fresh] = outputs.emplace(o.output, n); !fresh)
                throw InputError(loc, "-o " + o.output + " is line " + std::to_string(it->second) + "'s file too");
            const int sides = int(o.gen.backward) + int(o.gen.forward);
            j.cost = double(make_basis(o.gen).incident_count()) * double(o.gen.samples) * sides *
                     (o.gen.target_error > 0 ? 4.0 : 1.0) * double(std::max<std::size_t>(1, o.bands.size()));
        } catch (const InputError& e) {
            j.error = e.message();
        }
        jobs.push_back(std::move(j));
    }
    if (jobs.empty()) throw InputError(file + ": no jobs (one genbsdf command line per line)");
    return jobs;
}

namespace {

// One job, run here: its outcome.
FarmOutcome run_one(const std::string& file, FarmJob& j, const JobHooks& hooks) {
    const std::string where = file + ":" + std::to_string(j.line) + ": ";
    JobHooks h = hooks;
    if (hooks.warn) h.warn = [&](const std::string& m) { hooks.warn(where + m); };
    if (hooks.note) h.note = [&](const std::string& m) { hooks.note(where + m); };
    FarmOutcome r;
    r.line = j.line;
    if (!j.error.empty()) {
        r.error = j.error;
        return r;
    }
    for (const std::string& w : j.options.warnings)
        if (hooks.warn) hooks.warn(where + w);
    const auto t0 = std::chrono::steady_clock::now();
    try {
        run(j.options, join_args(j.args), h);
        r.ok = true;
    } catch (const Cancelled&) {
        throw;
    } catch (const std::exception& e) {
        r.error = e.what();
    }
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

// Farm messages (tags apart from generate()'s, distributed.h).
enum FarmTag : int { kReady = 11, kJob = 12, kStop = 13 };

std::vector<char> encode_outcome(const FarmOutcome& r) {
    std::string s = std::to_string(r.line) + " " + (r.ok ? "1" : "0") + " " + std::to_string(r.seconds) + " " + r.error;
    return std::vector<char>(s.begin(), s.end());
}

FarmOutcome decode_outcome(const std::vector<char>& b) {
    const std::string s(b.begin(), b.end());
    FarmOutcome r;
    std::size_t p1 = s.find(' '), p2 = s.find(' ', p1 + 1), p3 = s.find(' ', p2 + 1);
    r.line = std::stoi(s.substr(0, p1));
    r.ok = s.substr(p1 + 1, p2 - p1 - 1) == "1";
    r.seconds = std::stod(s.substr(p2 + 1, p3 - p2 - 1));
    r.error = p3 == std::string::npos ? "" : s.substr(p3 + 1);
    return r;
}

// Under mpirun: rank 0 hands out the jobs, longest first, to whichever rank
// asks (itself included, on a thread of its own: MPI calls stay on this one).
std::vector<FarmOutcome> farm_over_ranks(const std::string& file, std::vector<FarmJob>& jobs, const JobHooks& hooks,
                                         RankLink& link) {
    std::vector<FarmOutcome> out;
    if (link.rank() != 0) {
        std::vector<char> msg;  // the last outcome, with the next request
        for (;;) {
            link.send(0, kReady, msg);
            int from = 0, tag = 0;
            std::vector<char> bytes;
            receive_any(link, from, tag, bytes);
            if (tag == kStop) break;
            const std::size_t k = std::stoul(std::string(bytes.begin(), bytes.end()));
            if (k >= jobs.size()) throw std::runtime_error("rank 0 sent job " + std::to_string(k));
            const FarmOutcome r = run_one(file, jobs[k], hooks);
            out.push_back(r);
            msg = encode_outcome(r);
        }
        link.flush();
        return out;
    }
    std::mutex mutex;
    std::size_t next = 0;
    auto take = [&]() -> std::ptrdiff_t {
        std::lock_guard<std::mutex> lock(mutex);
        return next < jobs.size() ? std::ptrdiff_t(next++) : -1;
    };
    std::exception_ptr local_error;
    std::thread local([&] {
        try {
            for (std::ptrdiff_t k; (k = take()) >= 0;) {
                FarmOutcome r = run_one(file, jobs[std::size_t(k)], hooks);
                std::lock_guard<std::mutex> lock(mutex);
                out.push_back(std::move(r));
            }
        } catch (...) {
            local_error = std::current_exception();
        }
    });
    int stopped = 0;
    while (stopped < link.size() - 1) {
        int from = 0, tag = 0;
        std::vector<char> bytes;
        receive_any(link, from, tag, bytes);
        if (tag != kReady) continue;
        if (!bytes.empty()) {
            std::lock_guard<std::mutex> lock(mutex);
            out.push_back(decode_outcome(bytes));
        }
        const std::ptrdiff_t k = take();
        if (k < 0) {
            link.send(from, kStop, {});
            ++stopped;
        } else {
            const std::string s = std::to_string(k);
            link.send(from, kJob, std::vector<char>(s.begin(), s.end()));
        }
    }
    local.join();
    link.flush();
    if (local_error) std::rethrow_exception(local_error);
    return out;
}

}  // namespace

std::vector<FarmOutcome> run_jobs(const std::string& file, std::vector<FarmJob> jobs, const JobHooks& hooks,
                                  RankLink* ranks) {
    // Longest first (a stable order for equal estimates: the file's).
    std::stable_sort(jobs.begin(), jobs.end(), [](const FarmJob& a, const FarmJob& b) { return a.cost > b.cost; });
    if (ranks) return farm_over_ranks(file, jobs, hooks, *ranks);
    std::vector<FarmOutcome> out;
    for (FarmJob& j : jobs) out.push_back(run_one(file, j, hooks));
    return out;
}

}  // namespace bsdf::job
