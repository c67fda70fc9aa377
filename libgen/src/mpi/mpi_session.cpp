// MpiSession (mpi_session.h).
#include <libgen/mpi/mpi_session.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <deque>
#include <stdexcept>
#include <string>
#include <thread>

#include <mpi.h>

namespace bsdf {

namespace {

void check(int rc, const char* what) {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int n = 0;
    MPI_Error_string(rc, text, &n);
    throw std::runtime_error(std::string("MPI: ") + what + ": " + std::string(text, std::size_t(n)));
}

class MpiLink final : public RankLink {
public:
    MpiLink() {
        check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
        check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
    }
    ~MpiLink() override {
        try {
            flush();
        } catch (...) {
        }
    }
    int rank() const override { return rank_; }
    int size() const override { return size_; }

    void send(int to, int tag, std::vector<char> bytes) override {
        if (bytes.size() > std::size_t(INT_MAX)) throw std::runtime_error("MPI: a message of more than 2 GiB");
        sent_ += bytes.size();
        pending_.push_back({MPI_REQUEST_NULL, std::move(bytes)});
        Pending& p = pending_.back();
        check(MPI_Isend(p.bytes.data(), int(p.bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD, &p.request),
              "MPI_Isend");
        reap();
    }

    bool receive(int& from, int& tag, std::vector<char>& bytes, int wait_us) override {
        const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(wait_us);
        for (;;) {
            reap();
            int flag = 0;
            MPI_Status st;
            check(MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
            if (flag) {
                int n = 0;
                check(MPI_Get_count(&st, MPI_BYTE, &n), "MPI_Get_count");
                bytes.resize(std::size_t(n));
                check(MPI_Recv(bytes.data(), n, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
                      "MPI_Recv");
                from = st.MPI_SOURCE;
                tag = st.MPI_TAG;
                received_ += std::uint64_t(n);
                return true;
            }
            if (std::chrono::steady_clock::now() >= until) return false;
            // Sleep rather than spin, and not briefly: a rank's threads trace on
            // its cores, and each wake-up here preempts one of them (callers
            // hold enough work that a few milliseconds of latency cost nothing).
            const auto left = std::chrono::duration_cast<std::chrono::microseconds>(until - std::chrono::steady_clock::now());
            std::this_thread::sleep_for(std::min(left, std::chrono::microseconds(2000)));
        }
    }

    void flush() override {
        for (Pending& p : pending_) check(MPI_Wait(&p.request, MPI_STATUS_IGNORE), "MPI_Wait");
        pending_.clear();
    }

    std::uint64_t sent_ = 0, received_ = 0;

private:
    struct Pending {
        MPI_Request request;
        std::vector<char> bytes;
    };
    // Frees the buffers of the sends that completed, oldest first.
    void reap() {
        while (!pending_.empty()) {
            int done = 0;
            check(MPI_Test(&pending_.front().request, &done, MPI_STATUS_IGNORE), "MPI_Test");
            if (!done) break;
            pending_.pop_front();
        }
    }
    int rank_ = 0, size_ = 1;
    std::deque<Pending> pending_;
};

}  // namespace

struct MpiSession::Impl {
    std::unique_ptr<MpiLink> link;
};

MpiSession::MpiSession(int& argc, char**& argv) : impl_(std::make_unique<Impl>()) {
    int provided = 0;
    check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
    if (provided < MPI_THREAD_FUNNELED) {
        MPI_Finalize();
        throw std::runtime_error("MPI: this MPI library does not support threads (MPI_THREAD_FUNNELED)");
    }
    impl_->link = std::make_unique<MpiLink>();
}

MpiSession::~MpiSession() {
    impl_->link.reset();
    MPI_Finalize();
}

RankLink& MpiSession::link() { return *impl_->link; }

void MpiSession::abort(int status) {
    MPI_Abort(MPI_COMM_WORLD, status);
    std::_Exit(status);
}

std::uint64_t MpiSession::bytes_sent() const { return impl_->link->sent_; }
std::uint64_t MpiSession::bytes_received() const { return impl_->link->received_; }

}  // namespace bsdf
