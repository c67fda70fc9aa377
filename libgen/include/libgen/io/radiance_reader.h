// Radiance scene reader (spec/mgf-subset.md Part C §11-12): surfaces polygon,
// ring, cylinder/tube, cone/cup, sphere/bubble (curved ones tessellated);
// materials plastic, metal, trans, glass, dielectric, mirror, plastic2/metal2
// (isotropic: mean roughness, with a warning), BSDF and aBSDF (a BSDF XML file
// on the surface, traced through libreduce's Bsdf: scene/bsdf_layer.h; the
// argument rules in src/io/radiance_bsdf_material.h; the file's data of
// ReadOptions::spectrum), void and alias; modifiers by name,
// a later definition replacing an earlier one for later references.
//
// A line starting with `!` is a command run through /bin/sh in the directory of the
// file (as Radiance's readobj does) and its output is read in its place; a command
// the shell cannot find is a fatal error naming it (sawtooth.rad needs genprism).
// When Radiance's xform is not installed, a plain `!xform [options] file..` line
// (no pipes or other shell syntax) is expanded by a built-in xform with a warning:
// -t -rx -ry -rz -s -mx -my -mz -i -a as in MGF's xf, -I (invert), -m mod (surfaces
// only), -n prefix (object names); -e and -c are accepted and ignored. Likewise
// `!genblinds args` and `!genblinds args | xform options` (frads' blinds) run a
// built-in genblinds (radiance_genblinds.h, Radiance's output byte for byte) when
// Radiance's genblinds, or the xform of the pipe, is not installed.
// mgf2rad's one-sided form `void mixfunc m 4 m void if(Rdot,1,0) .` gives the front
// and back sides their own materials; illum is its alternate material (invisible
// without one). Other Radiance types: patterns and textures are ignored with a warning; light
// sources and other unsupported materials absorb, with a warning; instance and mesh
// are errors (frozen geometry); anything else is an unknown type (error).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <libgen/scene/scene.h>
#include <libgen/io/scene_input.h>

namespace bsdf {

Scene read_radiance(const std::filesystem::path& file, const ReadOptions& options = {});
// Several files read as one scene, in order (as genBSDF concatenates its inputs):
// a modifier defined in one file can be used in the next.
Scene read_radiance(const std::vector<std::filesystem::path>& files, const ReadOptions& options = {});
// `name` labels errors; commands run in `dir`.
Scene read_radiance_string(const std::string& text, const std::string& name, const ReadOptions& options = {},
                           const std::filesystem::path& dir = ".");

}  // namespace bsdf
