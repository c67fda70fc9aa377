// The level-2 sweep shared by the reducers (tensor_tree.cpp's Builder and
// noise_reduce.cpp): one task per level-2 box of the first R-2 (incident)
// dimensions, each sweeping the last two (exiting) dimensions in memory order,
// so a task reads a contiguous run of the grid.
#pragma once

#include <cstddef>

namespace bsdf {

// Tasks of a rank-R grid with n2 level-2 boxes per dimension: n2^(R-2).
inline std::size_t level2_tasks(int R, int n2) {
    std::size_t n = 1;
    for (int d = 0; d < R - 2; ++d) n *= std::size_t(n2);
    return n;
}

// Calls f(b) for the level-2 boxes of task t, b their lowest grid cell.
template <class F>
void for_each_level2_box(std::size_t t, int R, int n2, F&& f) {
    int b[4] = {0, 0, 0, 0};
    std::size_t rest = t;
    for (int d = R - 3; d >= 0; --d) {
        b[d] = int(rest % std::size_t(n2)) << 2;
        rest /= std::size_t(n2);
    }
    for (int i = 0; i < n2; ++i)
        for (int j = 0; j < n2; ++j) {
            b[R - 2] = i << 2;
            b[R - 1] = j << 2;
            f(static_cast<const int*>(b));
        }
}

}  // namespace bsdf
