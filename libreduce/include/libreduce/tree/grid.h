// A full-resolution tensor grid: N = 2^g cells per dimension, rank 3 or 4, float
// values, in Radiance's index order (spec/rttree-reduce.md §3):
//   rank 4: ((ix*N + iy)*N + ox)*N + oy      (oy fastest, ix slowest)
//   rank 3: (ix*N + ox)*N + oy, live half ix < N/2 only.
// The rank-3 dead half (ix >= N/2) is not stored; it reads as 0.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <libreduce/core/error.h>

namespace bsdf {

class Grid {
public:
    Grid() = default;
    // Zero-filled grid. Throws UsageError for an unsupported rank or log2 size, or
    // when the values would not fit in memory (checked before allocating).
    Grid(int rank, int log2_res);
    Grid(const Grid& other);
    Grid& operator=(const Grid& other);
    Grid(Grid&& other) noexcept { swap(other); }
    Grid& operator=(Grid&& other) noexcept { Grid tmp(std::move(other)); swap(tmp); return *this; }
    ~Grid();
    void swap(Grid& o) noexcept {
        std::swap(rank_, o.rank_); std::swap(log2_, o.log2_);
        std::swap(data_, o.data_); std::swap(size_, o.size_); std::swap(read_only_, o.read_only_);
        std::swap(owned_, o.owned_);
    }

    int rank() const { return rank_; }
    int log2_res() const { return log2_; }
    int res() const { return 1 << log2_; }
    // Number of stored values (rank 3: the live half, N^3/2).
    std::size_t size() const { return size_; }
    float* data() { make_writable(); return data_; }
    const float* data() const { return data_; }
    // Replaces the storage by a private, read-only mapping of `fd` from `offset`
    // (page aligned, regular file holding at least size() floats). The first
    // write access (data(), ref()) turns it into copy-on-write memory.
    bool map_file(int fd, long offset);
    // A read-only view of `data` (size() floats of this shape, in the stored
    // order), which must outlive the grid: no copy is made until the first write
    // access, which copies it into the grid's own memory.
    static Grid view(int rank, int log2_res, const float* data);
    // Stride of dimension d in the stored order (dimension 0 slowest).
    std::size_t stride(int d) const { return std::size_t(1) << (std::size_t(log2_) * (rank_ - 1 - d)); }

    // Value of a cell c[0..rank-1] (the rank-3 dead half is 0).
    float at(const int* c) const {
        const int n = res();
        if (rank_ == 3) {
            if (c[0] >= n / 2) return 0.0f;
            return data_[(std::size_t(c[0]) * n + c[1]) * n + c[2]];
        }
        return data_[((std::size_t(c[0]) * n + c[1]) * n + c[2]) * n + c[3]];
    }
    float& ref(const int* c) {
        make_writable();
        const int n = res();
        if (rank_ == 3) return data_[(std::size_t(c[0]) * n + c[1]) * n + c[2]];
        return data_[((std::size_t(c[0]) * n + c[1]) * n + c[2]) * n + c[3]];
    }

    // Bytes a grid of this shape needs, or 0 if the count overflows.
    static std::uint64_t bytes_needed(int rank, int log2_res);
    static constexpr int kMinLog2 = 1;
    static constexpr int kMaxLog2Rank4 = 12;  // 2^48 values: far beyond memory anyway
    static constexpr int kMaxLog2Rank3 = 16;

private:
    // Page-aligned anonymous memory (zero on first touch, huge pages where the
    // kernel allows): no zero-fill pass over a 64 MiB grid before reading it.
    int rank_ = 4;
    int log2_ = 0;
    void make_writable();
    float* data_ = nullptr;
    std::size_t size_ = 0;
    bool read_only_ = false;
    bool owned_ = true;  // false for a view (not unmapped)
};

enum class GridFormat { Ascii, Float, Double };

// Reading the values of a grid as rttree_reduce does (spec/rttree-reduce.md §3).
// ASCII words are read as scanf("%f") reads them (correctly rounded to float);
// doubles are converted to float first. By default NaN and negative values
// become 0 and are counted (-0 is not negative and stays, as in Radiance); the
// first of each is reported by position. Errors (InputError naming the source,
// the 1-based value index and, for ASCII, the line; the first problem in input
// order wins): running out of values, a word that is not a number, an infinite
// value or one beyond float range, and with `strict` also NaN and negative values.
// Something other than white space after the last value is reported, not thrown.
struct GridReadReport {
    std::size_t nan_count = 0;
    std::size_t negative_count = 0;
    // The first NaN or negative value: its 1-based position among the values and,
    // for ASCII input, its line (0 otherwise). Meaningful when a count is > 0.
    std::size_t first_nan_index = 0, first_negative_index = 0;
    long first_nan_line = 0, first_negative_line = 0;
    bool data_past_end = false;  // something other than white space after the last value
    long past_end_line = 0;
    bool values_checked = true;  // false: see GridReadOptions::check_values
};

struct GridReadOptions {
    int threads = 0;     // 0: every core; the result does not depend on it
    bool strict = false;  // NaN and negative values are errors
    // false: a regular file of binary floats is mapped and not scanned
    // (values_checked = false in the report); the caller validates it in its own
    // first pass over the data (Reduction::has_invalid_values) and calls
    // check_grid_values only when that finds something. Other inputs are always
    // checked. Must stay true when the grid is modified before that pass (-a).
    bool check_values = true;
};

GridReadReport read_grid(std::FILE* in, const std::string& source, GridFormat format, Grid& grid,
                         const GridReadOptions& options = {});

// The value checks of read_grid on a grid in memory (binary positions).
GridReadReport check_grid_values(Grid& grid, const std::string& source, bool strict = false);

// Writes the stored values (rank 3: live half) in the given format; used by
// tests and benchmarks, and by generators that pipe into rttree_reduce.
void write_grid(std::FILE* out, GridFormat format, const Grid& grid);

// Reciprocity / symmetry averaging (spec/rttree-reduce.md §4): rank 3 mirrors the
// exiting distribution about the incidence plane; rank 4 enforces Helmholtz
// reciprocity of a reflection distribution. Single-precision arithmetic.
void reciprocity_average(Grid& grid);

// The cell that reciprocity pairs with cell c of a grid of rank `rank` and N
// cells per dimension (spec/rttree-reduce.md §4), rev(k) = N - 1 - k: rank 4
// (I, O) ~ (rev O, rev I), rank 3 (ix, ox, oy) ~ (ix, ox, rev oy). A cell may be
// its own partner. reciprocity_average and the noise-aware reduction use it.
inline void reciprocal_cell(int rank, int n, const int* c, int* out) {
    if (rank == 3) {
        out[0] = c[0]; out[1] = c[1]; out[2] = n - 1 - c[2]; out[3] = 0;
    } else {
        out[0] = n - 1 - c[2]; out[1] = n - 1 - c[3]; out[2] = n - 1 - c[0]; out[3] = n - 1 - c[1];
    }
}

}  // namespace bsdf
