#include <libgen/scene/xform.h>

#include <charconv>
#include <cmath>

namespace bsdf {

Transform Transform::then(const Transform& b) const {
    Transform r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 4; ++j) {
            double s = j == 3 ? b.m[i][3] : 0.0;
            for (int k = 0; k < 3; ++k) s += b.m[i][k] * m[k][j];
            r.m[i][j] = s;
        }
    }
    r.scale = scale * b.scale;
    r.mirrored = mirrored != b.mirrored;
    return r;
}

Transform Transform::translate(Vec3 t) {
    Transform r;
    r.m[0][3] = t.x;
    r.m[1][3] = t.y;
    r.m[2][3] = t.z;
    return r;
}

Transform Transform::rotate(int axis, double degrees) {
    Transform r;
    const double a = degrees * kPi / 180, c = std::cos(a), s = std::sin(a);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    r.m[i][i] = c;
    r.m[i][j] = -s;
    r.m[j][i] = s;
    r.m[j][j] = c;
    return r;
}

Transform Transform::uniform_scale(double s) {
    Transform r;
    for (int i = 0; i < 3; ++i) r.m[i][i] = s;
    r.scale = std::fabs(s);
    r.mirrored = s < 0;
    return r;
}

Transform Transform::mirror(int axis) {
    Transform r;
    r.m[axis][axis] = -1;
    r.mirrored = true;
    return r;
}

double parse_number(const std::string& token, const FileLoc& loc, const char* what) {
    double v = 0;
    const char* b = token.data();
    const char* e = b + token.size();
    if (b != e && *b == '+') ++b;  // from_chars rejects a leading '+'
    const auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e || !std::isfinite(v))
        throw InputError(loc, std::string("malformed ") + what + " '" + token + "'");
    return v;
}

long parse_integer(const std::string& token, const FileLoc& loc, const char* what) {
    long v = 0;
    const char* b = token.data();
    const char* e = b + token.size();
    if (b != e && *b == '+') ++b;
    const auto [p, ec] = std::from_chars(b, e, v);
    if (ec != std::errc() || p != e) throw InputError(loc, std::string("malformed ") + what + " '" + token + "'");
    return v;
}

XfSpec parse_xf(const std::vector<std::string>& args, const FileLoc& loc) {
    XfSpec spec;
    XfSpec::Step cur;  // the step being accumulated
    bool cur_used = false;
    auto flush = [&] {
        if (cur_used || cur.array) spec.steps.push_back(cur);
        cur = XfSpec::Step{};
        cur_used = false;
    };
    std::string opt;
    auto num = [&](std::size_t& i) {
        if (i + 1 >= args.size()) throw InputError(loc, "transform option " + opt + " needs a value");
        return parse_number(args[++i], loc);
    };
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string a = args[i];
        opt = a;
        if (a == "-t") {
            Vec3 t;
            t.x = num(i);
            t.y = num(i);
            t.z = num(i);
            cur.t = cur.t.then(Transform::translate(t));
        } else if (a == "-rx" || a == "-ry" || a == "-rz") {
            cur.t = cur.t.then(Transform::rotate(a[2] - 'x', num(i)));
        } else if (a == "-s") {
            const double s = num(i);
            if (s == 0) throw InputError(loc, "zero scale factor");
            cur.t = cur.t.then(Transform::uniform_scale(s));
        } else if (a == "-mx" || a == "-my" || a == "-mz") {
            cur.t = cur.t.then(Transform::mirror(a[2] - 'x'));
        } else if (a == "-i" || a == "-a") {
            if (i + 1 >= args.size()) throw InputError(loc, "transform option " + a + " needs a count");
            const long n = parse_integer(args[++i], loc, "count");
            if (n < 1) throw InputError(loc, "transform count must be positive: " + args[i]);
            flush();
            cur.count = int(n);
            cur.array = a == "-a";
        } else {
            throw InputError(loc, "unknown transform option '" + a + "'");
        }
        cur_used = true;
    }
    flush();
    return spec;
}

std::vector<XfInstance> XfSpec::instances() const {
    std::vector<XfInstance> out(1);
    for (const Step& s : steps) {
        if (!s.array) {
            for (XfInstance& inst : out)
                for (int k = 0; k < s.count; ++k) inst.transform = inst.transform.then(s.t);
            continue;
        }
        std::vector<XfInstance> next;
        next.reserve(out.size() * std::size_t(s.count));
        for (const XfInstance& inst : out) {
            Transform t = inst.transform;
            for (int k = 0; k < s.count; ++k) {
                XfInstance n{t, inst.index};
                n.index.push_back(k);
                next.push_back(std::move(n));
                t = t.then(s.t);
            }
        }
        out = std::move(next);
    }
    return out;
}

}  // namespace bsdf
