#include <libreduce/tree/zero_fill.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace bsdf {

namespace {

// What a subtree stores: the sum of its values weighted by their share of the
// node's volume (its mean), and whether one of its stored values is 0.
struct Sub {
    double mean = 0;
    bool zero = false;
};

class Filler {
public:
    explicit Filler(const TensorTree& t) : in_(t), K_(t.fanout()), collapse_(t.nodes().size(), 0) {}

    // Pass 1, bottom up: the node's mean and zeros as the result will store it.
    Sub scan(std::uint32_t slot) {
        const TensorTree::Node& n = in_.nodes()[slot];
        if (!n.is_branch()) {
            const std::size_t count = std::size_t(1) << (std::size_t(n.log2_res) * std::size_t(in_.rank()));
            Sub s;
            for (std::size_t k = 0; k < count; ++k) {
                const double v = in_.values()[n.first + k];
                s.mean += v;
                s.zero = s.zero || v == 0;
            }
            s.mean /= double(count);
            if (count > 1 && s.zero && s.mean > 0) {
                collapse_[slot] = 1;
                s.zero = false;
            }
            return s;
        }
        Sub s;
        for (int c = 0; c < K_; ++c) {
            const Sub cs = scan(n.first + std::uint32_t(c));
            s.mean += cs.mean;
            s.zero = s.zero || cs.zero;
        }
        s.mean /= K_;
        if (s.zero && s.mean > 0) {
            collapse_[slot] = 1;
            s.zero = false;
        }
        return s;
    }

    // Rank 3: the root's live children only (bit 0 of a child clear); the root
    // itself stays a branch.
    void scan_root() {
        const TensorTree::Node& root = in_.nodes()[0];
        if (in_.rank() == 3 && root.is_branch()) {
            for (int c = 0; c < K_; ++c)
                if ((c & 1) == 0) scan(root.first + std::uint32_t(c));
        } else if (in_.rank() == 4) {
            scan(0);
        }
    }

    // Pass 2: the tree with the collapsed nodes as one-value leaves, laid out as
    // TensorTree::build does (a branch's children together, then depth first).
    void copy(std::uint32_t slot, TensorTree& out, std::uint32_t to, bool dead) {
        const TensorTree::Node& n = in_.nodes()[slot];
        if (collapse_[slot]) {
            out.nodes()[to] = {std::uint32_t(out.values().size()), 0};
            out.values().push_back(float(mean_of(slot)));
            ++filled_;
            return;
        }
        if (!n.is_branch()) {
            const std::size_t count = std::size_t(1) << (std::size_t(n.log2_res) * std::size_t(in_.rank()));
            out.nodes()[to] = {std::uint32_t(out.values().size()), n.log2_res};
            for (std::size_t k = 0; k < count; ++k) {
                const float v = in_.values()[n.first + k];
                out.values().push_back(v);
                zeros_ += !dead && v == 0;
            }
            return;
        }
        const std::uint32_t first = std::uint32_t(out.nodes().size());
        out.nodes().resize(out.nodes().size() + std::size_t(K_));
        out.nodes()[to] = {first, -1};
        for (int c = 0; c < K_; ++c)
            copy(n.first + std::uint32_t(c), out, first + std::uint32_t(c),
                 dead || (slot == 0 && in_.rank() == 3 && (c & 1) != 0));
    }

    std::uint64_t filled() const { return filled_; }
    std::uint64_t zeros() const { return zeros_; }

private:
    // The mean of the stored values below slot, each by its share of the volume.
    double mean_of(std::uint32_t slot) const {
        const TensorTree::Node& n = in_.nodes()[slot];
        if (!n.is_branch()) {
            const std::size_t count = std::size_t(1) << (std::size_t(n.log2_res) * std::size_t(in_.rank()));
            double s = 0;
            for (std::size_t k = 0; k < count; ++k) s += in_.values()[n.first + k];
            return s / double(count);
        }
        double s = 0;
        for (int c = 0; c < K_; ++c) s += mean_of(n.first + std::uint32_t(c));
        return s / K_;
    }

    const TensorTree& in_;
    int K_;
    std::vector<std::uint8_t> collapse_;
    std::uint64_t filled_ = 0, zeros_ = 0;
};

}  // namespace

ZeroFill fill_zero_leaves(const TensorTree& tree) {
    ZeroFill r;
    if (tree.empty()) return r;
    Filler f(tree);
    f.scan_root();
    r.tree = TensorTree(tree.rank());
    r.tree.nodes().resize(1);
    f.copy(0, r.tree, 0, false);
    r.filled = f.filled();
    r.zeros_left = f.zeros();
    return r;
}

TreeFloor tree_floor(const TensorTree& tree) {
    TreeFloor f;
    bool any = false;
    tree.for_each_cell([&](const TreeCell& c) {
        if (tree.rank() == 3 && c.lo[0] >= 0.5) return;  // the dead half
        f.least = any ? std::min(f.least, c.value) : c.value;
        any = true;
        f.zeros += c.value == 0;
    });
    return f;
}

}  // namespace bsdf
