// Writes a synthetic full-resolution BSDF grid for the reducer benchmark: a
// narrow specular lobe on a diffuse floor. The lobe sits on the diagonal
// (incident cell == exiting cell, the mirror / straight-through direction of
// spec/tensor-tree.md §3.2), Gaussian in the Shirley-Chiu square distance.
//
//   make_peaked_grid -r 4|3 -g G -f a|f|d [-w width] > grid
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>
#include <charconv>

int main(int argc, char** argv) {
    int rank = 4, g = 6;
    char fmt = 'f';
    double width = 0.03;  // lobe sigma in square units
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!std::strcmp(argv[i], "-r")) rank = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "-g")) g = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "-f")) fmt = argv[i + 1][0];
        else if (!std::strcmp(argv[i], "-w")) width = std::atof(argv[i + 1]);
        else { std::fprintf(stderr, "usage: make_peaked_grid -r 4|3 -g G -f a|f|d [-w width]\n"); return 1; }
    }
    const int n = 1 << g;
    const double floor_v = 0.2 / 3.14159265358979;
    const double peak = 0.5 / (3.14159265358979 * width * width);
    const double inv2s2 = 1.0 / (2 * width * width);
    std::vector<float> row(n);
    std::string text;
    const int n0 = rank == 4 ? n : n / 2;
    const int n1 = rank == 4 ? n : 1;
    for (int ix = 0; ix < n0; ++ix)
        for (int iy = 0; iy < n1; ++iy) {
            const double px = (ix + 0.5) / n, py = rank == 4 ? (iy + 0.5) / n : 0.5;
            // rank 3: the lobe lies at ox = N-1-ix, p2 = 0.5 (tensor-tree.md §4.1)
            const double cx = rank == 4 ? px : 1.0 - px;
            for (int ox = 0; ox < n; ++ox) {
                for (int oy = 0; oy < n; ++oy) {
                    const double qx = (ox + 0.5) / n, qy = (oy + 0.5) / n;
                    const double d2 = (qx - cx) * (qx - cx) + (qy - py) * (qy - py);
                    row[oy] = float(floor_v + peak * std::exp(-d2 * inv2s2));
                }
                if (fmt == 'f') {
                    std::fwrite(row.data(), 4, n, stdout);
                } else if (fmt == 'd') {
                    for (float v : row) { double d = v; std::fwrite(&d, 8, 1, stdout); }
                } else {
                    text.clear();
                    char buf[32];
                    for (float v : row) {
                        int len = int(std::to_chars(buf, buf + sizeof buf, v).ptr - buf);
                        text.append(buf, len);
                        text.push_back('\n');
                    }
                    std::fwrite(text.data(), 1, text.size(), stdout);
                }
            }
        }
    return 0;
}
