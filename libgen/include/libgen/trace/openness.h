// The open fraction of a device at normal incidence: WINDOW's PermeabilityFactor
// and EffectiveOpennessFraction (issue 25), which its thermal model uses for the
// air flow through a shading layer. Measured from the geometry: the fraction of
// the straight lines along Z through the aperture rectangle (the -dim box's x-y
// extent) that meet no surface; a face invisible on both sides does not count,
// any other face (a pane, a slat, a BSDF proxy) closes the line.
//
// The lines are an n x n grid of cells, one jittered point per cell (a fixed
// hash: the same figure every run), in 8 interleaved replicates whose spread
// gives the standard error. Periodic mode changes nothing: a line along Z never
// crosses a side plane.
#pragma once

#include <cstdint>

#include <libgen/scene/scene.h>
#include <libgen/trace/embree_scene.h>

namespace bsdf {

struct Openness {
    double fraction = 0;  // open fraction of the aperture
    double error = 0;     // its standard error
    std::uint64_t lines = 0;
};

Openness measure_openness(const Scene& scene, const EmbreeScene& rt, Bounds box, int n = 512);

}  // namespace bsdf
