// One generate() over many processes (issue 22): the ranks of an MPI job, or
// threads standing in for them in tests. generate() on rank 0 plans every round,
// hands units of work (photons of one incident cell, or a range of its batches)
// to the ranks as they ask for them, folds the results in the fixed order and
// keeps the tallies; the other ranks only trace (distributed.cpp). This header is
// the transport: messages of bytes between ranks, nothing about MPI. The MPI
// transport lives in its own stage (libgen/mpi), built only when MPI is found.
//
// Every rank runs the same calls with the same configuration (the same command
// line): each loads the scene and calls generate() for each band in the same
// order; rank 0 checks that every rank traces the same scene and plan.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace bsdf {

class RankLink {
public:
    virtual ~RankLink() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    // Queues `bytes` for rank `to` (never itself); returns at once. Messages from
    // one rank to another arrive in the order sent.
    virtual void send(int to, int tag, std::vector<char> bytes) = 0;
    // The next message for this rank, from any rank: true with it filled in, or
    // false when none came within `wait_us` microseconds (0: do not wait).
    virtual bool receive(int& from, int& tag, std::vector<char>& bytes, int wait_us) = 0;
    // Blocks until every message this rank sent has left it.
    virtual void flush() = 0;
};

// Waits for the next message, however long it takes (under mpirun a rank that
// dies ends the whole job).
void receive_any(RankLink& link, int& from, int& tag, std::vector<char>& bytes);

// Whether an MPI launcher (Open MPI's mpirun, PMIx or PMI, as srun) started
// this process: its environment says so.
bool launched_by_mpi();

// `n` links joined in memory, one per rank (threads as ranks: the scheduler's
// tests, without MPI).
std::vector<std::unique_ptr<RankLink>> thread_links(int n);

}  // namespace bsdf
