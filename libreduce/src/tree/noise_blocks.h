// Cell access by level-1 blocks (Blocks), shared by the noise-aware reducer
// (noise_reduce.cpp) and reduce_like (reduce_like.cpp). Internal to src/tree/.
#pragma once

#include <cstddef>

#include <libreduce/tree/grid.h>

namespace bsdf::tree_internal {

// Cell access by level-1 blocks, shared by the reducer and reduce_like. Child
// order k: bit d of k is the offset along dimension d; leaf order j: dimension
// 0 slowest (tensor_tree.h).
class Blocks {
public:
    explicit Blocks(const Grid& g) : R_(g.rank()), K_(1 << g.rank()), N_(g.res()) {
        for (int k = 0; k < K_; ++k) {
            child_off_[k] = leaf_off_[k] = 0;
            for (int d = 0; d < R_; ++d) {
                child_bit_[k][d] = (k >> d) & 1;
                leaf_bit_[k][d] = (k >> (R_ - 1 - d)) & 1;
                child_off_[k] += std::size_t(child_bit_[k][d]) * g.stride(d);
                leaf_off_[k] += std::size_t(leaf_bit_[k][d]) * g.stride(d);
            }
        }
    }
    int rank() const { return R_; }
    int fanout() const { return K_; }
    // Offset along dimension d of child k (leaf = false) or leaf value k.
    int bit(int k, int d, bool leaf) const { return leaf ? leaf_bit_[k][d] : child_bit_[k][d]; }
    int res() const { return N_; }

    // load(), each cell averaged with its reciprocal as reciprocity_average
    // (grid.h) would leave it: values as 0.5 (a + b), variances as 0.25 (a + b)
    // (`factor`), a cell that is its own reciprocal unchanged. Reads the grids
    // without modifying them (they may be views of the caller's tallies).
    template <class T>
    void load_averaged(const Grid& g, const int* b, T* out, bool leaf, float factor) const {
        load(g, b, out, leaf);
        for (int k = 0; k < K_; ++k) {
            int c[4] = {0, 0, 0, 0};
            for (int d = 0; d < R_; ++d) c[d] = b[d] + (leaf ? leaf_bit_[k][d] : child_bit_[k][d]);
            if (R_ == 3 && c[0] >= N_ / 2) continue;  // dead: 0
            int p[4];
            reciprocal_cell(R_, N_, c, p);
            if (p[0] == c[0] && p[1] == c[1] && p[2] == c[2] && p[3] == c[3]) continue;
            out[k] = T(factor * (float(g.at(c)) + g.at(p)));
        }
    }

    // The cells of the level-1 block at b, in child order (leaf = false) or leaf
    // order; rank-3 dead cells read 0.
    template <class T>
    void load(const Grid& g, const int* b, T* out, bool leaf = false) const {
        const int half = N_ / 2;
        if (R_ == 3 && b[0] >= half) {  // the dead half
            for (int k = 0; k < K_; ++k) out[k] = T(0);
            return;
        }
        if (R_ == 3 && b[0] + 1 >= half) {  // g = 1: the block straddles the dead half
            for (int k = 0; k < K_; ++k) {
                int c[4] = {0, 0, 0, 0};
                for (int d = 0; d < R_; ++d) c[d] = b[d] + (leaf ? leaf_bit_[k][d] : child_bit_[k][d]);
                out[k] = T(g.at(c));
            }
            return;
        }
        std::size_t base = 0;
        for (int d = 0; d < R_; ++d) base += std::size_t(b[d]) * g.stride(d);
        const float* p = g.data() + base;
        const std::size_t* off = leaf ? leaf_off_ : child_off_;
        for (int k = 0; k < K_; ++k) out[k] = T(p[off[k]]);
    }

    // The box minimum of child c of the node (b, level l).
    void child(const int* b, int l, int c, int* out) const {
        for (int d = 0; d < 4; ++d) out[d] = d < R_ ? b[d] + (((c >> d) & 1) << (l - 1)) : 0;
    }
    // Row-major index (dimension 0 slowest) of the node (b, l) among level l's nodes.
    std::size_t index(const int* b, int l) const {
        std::size_t idx = 0;
        const std::size_t n = std::size_t(N_ >> l);
        for (int d = 0; d < R_; ++d) idx = idx * n + std::size_t(b[d] >> l);
        return idx;
    }
    // The inverse of index().
    void box(std::size_t idx, int l, int* b) const {
        const std::size_t n = std::size_t(N_ >> l);
        b[0] = b[1] = b[2] = b[3] = 0;
        for (int d = R_ - 1; d >= 0; --d) {
            b[d] = int(idx % n) << l;
            idx /= n;
        }
    }

private:
    int R_, K_, N_;
    int child_bit_[16][4] = {}, leaf_bit_[16][4] = {};
    std::size_t child_off_[16] = {}, leaf_off_[16] = {};
};

}  // namespace bsdf::tree_internal
