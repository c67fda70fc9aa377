// The variable-resolution tensor tree of the seed paper (section 2) and
// spec/tensor-tree.md §5-6: a piecewise-constant function on [0,1)^R, R = 3 or 4,
// stored as a 2^R-ary tree whose leaves are regular grids of 2^(R*k) values.
//
// Child order: child number c = sum_d b_d 2^d (dimension 0 least significant).
// Leaf values: row-major, dimension 0 slowest. The two orders are opposite.
//
// build() applies rttree_reduce's statistical merging rule (spec/rttree-reduce.md
// §5-6) to a full-resolution grid; the result prints exactly as Radiance's
// reducer output via encode_tree() (tree_text.h).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <libreduce/tree/grid.h>
#include <libreduce/basis/tensor_coords.h>

namespace bsdf {

struct ReduceConfig {
    double percentile = 95.0;        // -t: share of the finest blocks merged, [0, 100)
    bool reciprocity_average = false;  // -a
    int threads = 0;                 // 0: all cores (output does not depend on it)
};

// One leaf cell visited by TensorTree::for_each_cell: the box [lo, lo + edge)^R.
struct TreeCell {
    TreePoint lo{};
    double edge = 1.0;
    float value = 0.0f;
};

// rttree_reduce's statistics of a grid (spec/rttree-reduce.md §5-6): the
// pruned tree can be read from it without being stored. TensorTree::build
// stores it; write_reduced_tree (tree_text.h) prints it straight from the grid,
// so rttree_reduce needs little more memory than the grid itself. The grid must
// outlive the Reduction.
class Reduction {
public:
    // Reciprocity averaging (if asked), statistics and the threshold.
    Reduction(Grid& grid, const ReduceConfig& config);
    ~Reduction();
    Reduction(const Reduction&) = delete;
    Reduction& operator=(const Reduction&) = delete;

    // A node: the box of 2^level cells per dimension from grid cell `lo`.
    struct Box {
        std::array<int, 4> lo{};
        int level = 0;
    };
    // branch: 2^R children; leaf: one value, the box mean; block: the 2^R grid
    // values of a bottom node (level 1) kept at full resolution.
    enum class Kind { branch, leaf, block };

    int rank() const;
    double threshold() const;  // tau: nodes with measure > tau are kept
    // True if the grid held NaN, negative or infinite values (possible only for
    // a grid read with check_values = false); the statistics are then meaningless.
    bool has_invalid_values() const;
    Box root() const;
    Box child(const Box& b, int c) const;  // c = sum_d bit_d 2^d
    Kind kind(const Box& b) const;
    float mean(const Box& b) const;
    void block(const Box& b, float* out) const;  // leaf order, dimension 0 slowest

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

class TensorTree {
public:
    struct Node {
        // Branch: children are nodes[first .. first + 2^R). Leaf: values are
        // values[first .. first + res^R).
        std::uint32_t first = 0;
        std::int8_t log2_res = -1;  // -1 for a branch; leaf grid resolution 2^log2_res otherwise
        bool is_branch() const { return log2_res < 0; }
        friend bool operator==(const Node&, const Node&) = default;
    };

    TensorTree() = default;
    explicit TensorTree(int rank) : rank_(rank) {}

    // The statistical reduction of a full-resolution grid (rttree_reduce).
    // With `config.reciprocity_average` the grid is averaged in place first.
    static TensorTree build(Grid& grid, const ReduceConfig& config);
    // The exact tree of a grid: one leaf holding every value (culling off).
    static TensorTree from_grid(const Grid& grid);
    // A constant function: a single one-value leaf.
    static TensorTree constant(int rank, float value);

    int rank() const { return rank_; }
    int fanout() const { return 1 << rank_; }
    bool empty() const { return nodes_.empty(); }

    // Value at point p of [0,1)^R (tensor-tree.md §6; indices clamped).
    float lookup(const TreePoint& p) const;
    // The same, and the leaf cell holding p (its box corner, edge and value).
    TreeCell lookup_cell(const TreePoint& p) const;
    // Edge of the leaf cell containing p.
    double cell_edge(const TreePoint& p) const;

    // Visits every leaf cell in storage order.
    void for_each_cell(const std::function<void(const TreeCell&)>& fn) const;
    // Visits the leaf cells whose box contains the fixed coordinates: for each d
    // with fixed_mask bit d set, coordinate fixed[d] lies in the cell's extent.
    void for_each_cell_at(unsigned fixed_mask, const TreePoint& fixed,
                          const std::function<void(const TreeCell&)>& fn) const;
    // Volume-weighted average over the box [lo, hi) (tensor-tree.md §8).
    double box_average(const TreePoint& lo, const TreePoint& hi) const;
    // Edge of the smallest leaf cell.
    double min_cell_edge() const;

    // Resamples the tree to a full-resolution grid of resolution 2^log2_res.
    Grid to_grid(int log2_res) const;

    // Raw access (encoding, tests, flattening).
    const std::vector<Node>& nodes() const { return nodes_; }
    const std::vector<float>& values() const { return values_; }
    std::vector<Node>& nodes() { return nodes_; }
    std::vector<float>& values() { return values_; }

    friend bool operator==(const TensorTree&, const TensorTree&) = default;

private:
    int rank_ = 4;
    std::vector<Node> nodes_;    // nodes_[0] is the root
    std::vector<float> values_;
};

}  // namespace bsdf
