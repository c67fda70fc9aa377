// The open fraction at normal incidence (openness.h).
#include <libgen/trace/openness.h>

#include <algorithm>
#include <cmath>

#include <libgen/trace/rng.h>

namespace bsdf {

Openness measure_openness(const Scene& scene, const EmbreeScene& rt, Bounds box, int n) {
    constexpr int kReplicates = 8;
    Openness o;
    const Bounds sb = scene.bounds();
    const double top = std::max(box.hi.z, sb.empty() ? box.hi.z : sb.hi.z) + 1e-3;
    const double bottom = std::min(box.lo.z, sb.empty() ? box.lo.z : sb.lo.z) - 1e-3;
    const double dx = (box.hi.x - box.lo.x) / n, dy = (box.hi.y - box.lo.y) / n;
    const double eps = std::max({std::fabs(top), std::fabs(bottom), 1e-3}) * 4e-6;
    double open[kReplicates] = {}, count[kReplicates] = {};
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const std::uint64_t h = hash_key(0x6f70656e6e657373ull, std::uint64_t(i), std::uint64_t(j));
            const double x = box.lo.x + (i + u64_to_unit(h)) * dx;
            const double y = box.lo.y + (j + u64_to_unit(splitmix64_mix(h))) * dy;
            Vec3 org{x, y, top};
            bool blocked = false;
            for (int k = 0; k < 100000; ++k) {  // past faces invisible on both sides
                const RayHit hit = rt.intersect(org, {0, 0, -1}, 0, org.z - bottom);
                if (!hit.hit) break;
                const Triangle& t = scene.triangles[hit.triangle];
                if (!scene.materials[t.material[0]].is_invisible() || !scene.materials[t.material[1]].is_invisible()) {
                    blocked = true;
                    break;
                }
                org.z -= hit.t + eps;
            }
            const int r = (i + j * 3) % kReplicates;
            open[r] += blocked ? 0 : 1;
            count[r] += 1;
        }
    double mean = 0, m[kReplicates];
    for (int r = 0; r < kReplicates; ++r) {
        m[r] = count[r] > 0 ? open[r] / count[r] : 0;
        mean += m[r] / kReplicates;
        o.lines += std::uint64_t(count[r]);
    }
    double var = 0;
    for (double v : m) var += (v - mean) * (v - mean);
    o.fraction = mean;
    o.error = std::sqrt(var / (kReplicates - 1) / kReplicates);
    return o;
}

}  // namespace bsdf
