// genbsdf --jobs FILE (job_farm.h).
#include <libgen/job/job_farm.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <sstream>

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

std::vector<FarmOutcome> run_jobs(const std::string& file, std::vector<FarmJob> jobs, const JobHooks& hooks) {
    // Longest first (a stable order for equal estimates: the file's).
    std::stable_sort(jobs.begin(), jobs.end(), [](const FarmJob& a, const FarmJob& b) { return a.cost > b.cost; });
    std::vector<FarmOutcome> out;
    for (FarmJob& j : jobs) {
        const std::string where = file + ":" + std::to_string(j.line) + ": ";
        JobHooks h = hooks;
        if (hooks.warn) h.warn = [&](const std::string& m) { hooks.warn(where + m); };
        if (hooks.note) h.note = [&](const std::string& m) { hooks.note(where + m); };
        FarmOutcome r;
        r.line = j.line;
        if (!j.error.empty()) {
            r.error = j.error;
            out.push_back(r);
            continue;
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
        out.push_back(r);
    }
    return out;
}

}  // namespace bsdf::job
