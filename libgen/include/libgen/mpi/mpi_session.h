// The MPI transport of a run over ranks (issue 22; generate/ranks.h): a
// genbsdf started by mpirun (or srun) initialises MPI once, for the whole
// process, and hands the link to generate() and the task farm. Built only when
// CMake finds MPI (FASTBSDF_MPI); ranks exchange messages over MPI_COMM_WORLD
// with non-blocking sends and a polling receive that sleeps between probes, so
// that a waiting rank does not take a core from its tracing threads (Open MPI's
// blocking calls spin).
#pragma once

#include <cstdint>
#include <memory>

#include <libgen/generate/ranks.h>

namespace bsdf {

class MpiSession {
public:
    MpiSession(int& argc, char**& argv);  // MPI_Init_thread, MPI_THREAD_FUNNELED
    ~MpiSession();                         // MPI_Finalize
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    RankLink& link();
    // Ends every rank of the job (MPI_Abort) with this exit status.
    [[noreturn]] void abort(int status);
    // Message bytes this rank sent and received.
    std::uint64_t bytes_sent() const;
    std::uint64_t bytes_received() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace bsdf
