// How many rays pass through a tessellated slat in Embree's fast and robust modes
// (the measurement behind kFastLeakLimit, libgen/trace/embree_scene.h).
//
//   embree_leak [rays]   (default 2e7 per row)
//
// The slat and the rays are leak_probe.h's (no grazing ray, so every miss is a
// leak through an edge). Prints per mode and n: misses, their fraction, and
// fast_mode_leak's estimate (the automatic mode is fast where it is at most 1e-5).
#include <libgen/trace/embree_scene.h>
#include <libgen/trace/leak_probe.h>

#include <cstdio>
#include <cstdlib>

using namespace bsdf;

int main(int argc, char** argv) {
    const long rays = argc > 1 ? std::atol(argv[1]) : 20000000L;
    std::printf("%-7s %4s %10s %8s %10s %10s\n", "mode", "n", "rays", "misses", "fraction", "estimate");
    for (int n : {1, 4, 16, 64}) {
        const Scene scene = tessellated_slat(n);
        for (EmbreeMode mode : {EmbreeMode::fast, EmbreeMode::robust}) {
            EmbreeDevice dev;
            EmbreeScene rt(dev, scene, mode);
            const long miss = leaked_rays(rt, rays, 7);
            std::printf("%-7s %4d %10ld %8ld %10.3g %10.3g\n", rt.robust() ? "robust" : "fast", n, rays, miss,
                        double(miss) / double(rays), fast_mode_leak(scene));
        }
    }
}
