// Affine transforms of MGF `xf` / `i` (spec/mgf-subset.md §4) and Radiance xform
// arguments (§11): translate, rotate (degrees, counter-clockwise about the axis,
// right-hand rule), uniform scale, mirror, repeats (-i) and arrays (-a).
//
// Composition order: arguments act in the order written (the first is applied to
// the geometry first); `a.then(b)` applies a, then b.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <libreduce/core/error.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

struct Transform {
    double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    double scale = 1;      // uniform scale factor (radii, lengths)
    bool mirrored = false; // odd number of mirrors: face orientation reverses

    Vec3 point(Vec3 p) const {
        return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
                m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
                m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
    }
    Transform then(const Transform& b) const;

    static Transform translate(Vec3 t);
    static Transform rotate(int axis, double degrees);
    static Transform uniform_scale(double s);
    static Transform mirror(int axis);
};

// A parsed argument list: the instances it makes (one, or the product of the
// array sizes), each with its transform and array indices.
struct XfInstance {
    Transform transform;
    std::vector<int> index;  // one per -a, empty without arrays
};

struct XfSpec {
    struct Step {
        Transform t;
        int count = 1;     // applied count times (-i count), or k times for an array dimension
        bool array = false;
    };
    std::vector<Step> steps;
    std::vector<XfInstance> instances() const;
};

// Parses xf arguments (without the keyword). Throws InputError at `loc` for an
// unknown option, a missing or malformed number.
XfSpec parse_xf(const std::vector<std::string>& args, const FileLoc& loc);

// Strict number parsing for the readers: the whole token must be a finite number.
double parse_number(const std::string& token, const FileLoc& loc, const char* what = "number");
long parse_integer(const std::string& token, const FileLoc& loc, const char* what = "integer");

}  // namespace bsdf
