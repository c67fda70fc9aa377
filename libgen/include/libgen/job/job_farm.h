// genbsdf --jobs FILE (issue 22, the task farm): one genbsdf command line per
// line of FILE, each with its own -o, run in this process one after another
// (or, under mpirun, spread over the ranks), the longest first (estimated photons: incident cells x -c x sides, a
// target run counted 4 times), each with its own -n threads. A job that fails is
// reported with its line and message and the others go on.
//
// FILE: one command per line, words split as a shell splits them ('single' and
// "double" quotes, backslash escapes; no expansions), an optional leading
// "genbsdf" (or "genBSDF") word, blank lines and lines starting with # skipped.
// Relative paths are the working directory's, as for a shell script of the same
// lines. Each job must write its own file (-o): a missing -o, or two jobs with
// the same one, or an option that does not parse makes that job fail (before
// anything is traced), and the others go on. A job's file is byte for byte what
// the same line run alone writes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <libgen/job/genbsdf_job.h>
#include <libgen/job/genbsdf_options.h>

namespace bsdf {
class RankLink;
}

namespace bsdf::job {

struct FarmJob {
    int line = 0;                   // in FILE, from 1
    std::vector<std::string> args;  // without the leading "genbsdf"
    Options options;                // parsed
    double cost = 0;                // estimated photons
    std::string error;              // why the line cannot run ("" when it can)
};

// The jobs of FILE, parsed and checked; a line that cannot run keeps its reason
// in FarmJob::error. Throws InputError for a file that cannot be read or holds
// no jobs.
std::vector<FarmJob> read_jobs(const std::string& file);

// Words of one line, as a shell splits them; throws InputError at loc for an
// unterminated quote.
std::vector<std::string> shell_words(const std::string& line, const FileLoc& loc);

struct FarmOutcome {
    int line = 0;
    bool ok = false;
    std::string error;  // the failure's message
    double seconds = 0;
};

// Runs the jobs, longest first; `hooks` are every job's (its warnings and notes
// get "FILE:LINE: " in front). Returns each job's outcome, in the order run.
// With `ranks` (under mpirun, every rank calling it with the same FILE), rank 0
// hands the jobs out to whichever rank is free, itself included, and returns
// every job's outcome, in the order they finished; the other ranks return
// their own jobs'. Each job runs in one process, with its own -n threads.
std::vector<FarmOutcome> run_jobs(const std::string& file, std::vector<FarmJob> jobs, const JobHooks& hooks,
                                  RankLink* ranks = nullptr);

}  // namespace bsdf::job
