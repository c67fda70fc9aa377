// reduce_like (noise_reduce.h): a tree of a given shape whose leaf values are
// a grid's box means, formed as the noise-aware reducer forms them.
#include <libreduce/tree/noise_reduce.h>

#include "noise_blocks.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/parallel_for.h>

namespace bsdf {

namespace {

using tree_internal::Blocks;

// The mean of the box (b, l) as the reducer forms it: the child-order sum of
// the 2^R children's means over 2^R, down to the cells.
double box_mean(const Grid& g, const Blocks& cells, const int* b, int l) {
    if (l == 0) return double(g.at(b));
    const int K = cells.fanout();
    if (cells.rank() == 3 && b[0] >= cells.res() / 2) return 0.0;  // dead half
    double s = 0;
    if (l == 1) {
        double x[16];
        cells.load(g, b, x);
        for (int k = 0; k < K; ++k) s += x[k];
    } else {
        for (int c = 0; c < K; ++c) {
            int cb[4];
            cells.child(b, l, c, cb);
            s += box_mean(g, cells, cb, l - 1);
        }
    }
    return s / K;
}

struct LikeTask {
    std::uint32_t node;
    std::array<int, 4> lo;
    int level;
};

void fill_like(const Grid& g, const Blocks& cells, TensorTree& t, std::uint32_t node, const int* b, int l) {
    const TensorTree::Node nd = t.nodes()[node];
    const int R = cells.rank();
    if (nd.is_branch()) {
        for (int c = 0; c < cells.fanout(); ++c) {
            int cb[4];
            cells.child(b, l, c, cb);
            fill_like(g, cells, t, nd.first + std::uint32_t(c), cb, l - 1);
        }
        return;
    }
    const int k = nd.log2_res, n = 1 << k, sub = l - k;
    const std::size_t count = std::size_t(1) << (std::size_t(k) * std::size_t(R));
    for (std::size_t j = 0; j < count; ++j) {
        int sb[4] = {0, 0, 0, 0};
        std::size_t rest = j;
        for (int d = R - 1; d >= 0; --d) {  // leaf order: dimension 0 slowest
            sb[d] = b[d] + (int(rest % std::size_t(n)) << sub);
            rest /= std::size_t(n);
        }
        t.values()[nd.first + j] = float(box_mean(g, cells, sb, sub));
    }
}

}  // namespace

TensorTree reduce_like(const Grid& values, const TensorTree& shape) {
    if (shape.empty()) throw std::invalid_argument("reduce_like: empty shape tree");
    if (values.size() == 0) throw std::invalid_argument("reduce_like: empty grid");
    if (values.rank() != shape.rank())
        throw std::invalid_argument("reduce_like: a rank-" + std::to_string(values.rank()) + " grid for a rank-" +
                                    std::to_string(shape.rank()) + " tree");
    // Leaf cells are dyadic, so this comparison is exact.
    if (shape.min_cell_edge() < 1.0 / values.res())
        throw std::invalid_argument("reduce_like: the tree has cells finer than the grid's 1/" +
                                    std::to_string(values.res()));
    const Blocks cells(values);
    TensorTree out = shape;
    // The subtrees at depth 3 (or shallower leaves) are independent tasks; each
    // value is computed by one task in a fixed order.
    std::vector<LikeTask> tasks;
    auto gather = [&](auto&& self, std::uint32_t node, const int* b, int l, int depth) -> void {
        const TensorTree::Node& nd = out.nodes()[node];
        if (depth == 3 || !nd.is_branch()) {
            tasks.push_back({node, {b[0], b[1], b[2], b[3]}, l});
            return;
        }
        for (int c = 0; c < cells.fanout(); ++c) {
            int cb[4];
            cells.child(b, l, c, cb);
            self(self, nd.first + std::uint32_t(c), cb, l - 1, depth + 1);
        }
    };
    const int root[4] = {0, 0, 0, 0};
    gather(gather, 0, root, values.log2_res(), 0);
    tbb::parallel_for(std::size_t(0), tasks.size(), [&](std::size_t i) {
        fill_like(values, cells, out, tasks[i].node, tasks[i].lo.data(), tasks[i].level);
    });
    return out;
}

}  // namespace bsdf
