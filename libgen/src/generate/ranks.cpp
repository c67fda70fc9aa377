// thread_links (ranks.h): ranks as threads of one process, for tests.
#include <libgen/generate/ranks.h>

#include <chrono>
#include <cstdlib>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <stdexcept>

namespace bsdf {

namespace {

struct Message {
    int from = 0, tag = 0;
    std::vector<char> bytes;
};

struct Mailboxes {
    struct Box {
        std::mutex mutex;
        std::condition_variable cv;
        std::deque<Message> queue;
    };
    explicit Mailboxes(int n) : boxes(std::size_t(n)) {}
    std::vector<Box> boxes;
};

class ThreadLink final : public RankLink {
public:
    ThreadLink(std::shared_ptr<Mailboxes> boxes, int rank) : boxes_(std::move(boxes)), rank_(rank) {}
    int rank() const override { return rank_; }
    int size() const override { return int(boxes_->boxes.size()); }
    void send(int to, int tag, std::vector<char> bytes) override {
        if (to < 0 || to >= size() || to == rank_) throw std::logic_error("thread_links: no rank " + std::to_string(to));
        Mailboxes::Box& b = boxes_->boxes[std::size_t(to)];
        {
            std::lock_guard<std::mutex> lock(b.mutex);
            b.queue.push_back({rank_, tag, std::move(bytes)});
        }
        b.cv.notify_one();
    }
    bool receive(int& from, int& tag, std::vector<char>& bytes, int wait_us) override {
        Mailboxes::Box& b = boxes_->boxes[std::size_t(rank_)];
        std::unique_lock<std::mutex> lock(b.mutex);
        if (b.queue.empty() && wait_us > 0)
            b.cv.wait_for(lock, std::chrono::microseconds(wait_us), [&b] { return !b.queue.empty(); });
        if (b.queue.empty()) return false;
        Message m = std::move(b.queue.front());
        b.queue.pop_front();
        from = m.from;
        tag = m.tag;
        bytes = std::move(m.bytes);
        return true;
    }
    void flush() override {}

private:
    std::shared_ptr<Mailboxes> boxes_;
    int rank_;
};

}  // namespace

void receive_any(RankLink& link, int& from, int& tag, std::vector<char>& bytes) {
    while (!link.receive(from, tag, bytes, 2000)) {
    }
}

bool launched_by_mpi() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
        if (std::getenv(v)) return true;
    return false;
}

std::vector<std::unique_ptr<RankLink>> thread_links(int n) {
    if (n < 1) throw std::invalid_argument("thread_links: at least one rank");
    auto boxes = std::make_shared<Mailboxes>(n);
    std::vector<std::unique_ptr<RankLink>> v;
    for (int k = 0; k < n; ++k) v.push_back(std::make_unique<ThreadLink>(boxes, k));
    return v;
}

}  // namespace bsdf
