// pkgbsdf, document side: names, XML loading, proxy faces and their text, and the
// splicing of geometry into XML text (spec/pkgbsdf.md). The geometry side is in
// pkgbsdf_geometry.cpp (see pkgbsdf.h for why they are apart).
#include <libgen/package/pkgbsdf.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <unistd.h>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/xml/bsdf_document.h>
#include <libreduce/core/error.h>
#include <libreduce/xml/xml_reader.h>
#include <libreduce/xml/xml_writer.h>

namespace bsdf {

namespace {

constexpr double kTiny = 1e-6;  // pkgBSDF's FTINY for dimensions and offsets

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

}  // namespace

// --- names and input ----------------------------------------------------------------

std::string proxy_base_name(std::string_view file) {
    const std::size_t slash = file.find_last_of('/');
    std::string name(slash == std::string_view::npos ? file : file.substr(slash + 1));
    const std::size_t dot = name.find_last_of('.');
    // SDclipName: the '.' must be past the second character (a reference quirk
    // keeps "a.xml" whole, pkgbsdf.md §3).
    if (dot != std::string::npos && dot > 1) name.erase(dot);
    if (name.size() > 127) name.erase(0, name.size() - 127);
    return name;
}

bool has_xml_extension(std::string_view file) {
    if (file.size() < 5) return false;
    const std::string_view ext = file.substr(file.size() - 4);
    return ext[0] == '.' && std::tolower((unsigned char)ext[1]) == 'x' &&
           std::tolower((unsigned char)ext[2]) == 'm' && std::tolower((unsigned char)ext[3]) == 'l';
}

// --- what the XML file gives ---------------------------------------------------------

ProxySource read_proxy_source(const std::string& path, bool need_dimensions) {
    BsdfDocument doc = read_bsdf_document(path);
    const Bsdf bsdf(doc);  // full load: components and Lambertian extraction (pkgbsdf.md §4 item 1)
    ProxySource s;
    s.path = path;
    s.name = proxy_base_name(path);
    s.material_name = doc.material.name;
    s.manufacturer = doc.material.manufacturer;
    s.width = doc.material.width.value_or(0);
    s.height = doc.material.height.value_or(0);
    s.thickness = doc.material.thickness.value_or(0);
    if (need_dimensions && (!(s.width > kTiny) || !(s.height > kTiny))) throw InputError(FileLoc{path, 0}, "zero width or height");
    if (doc.geometry && !doc.geometry->mgf.empty()) {
        s.has_geometry = true;
        s.mgf = doc.geometry->mgf;
        s.mgf_unit = doc.geometry->unit;
        s.mgf_metres = doc.geometry->mgf_in_metres();
    }
    // "Reflection Front" is Radiance's back reflection (xml-format.md §5.1); the
    // component is null when only its Lambertian part survived (xml-format.md §9).
    s.nondiffuse_back_reflection = bsdf.component(BlockDirection::ReflectionFront) != nullptr;
    return s;
}

// --- the proxy scene -----------------------------------------------------------------

std::vector<ProxyFace> proxy_faces(const ProxySource& src) {
    std::vector<double> offsets;
    if (!src.has_geometry) {
        offsets.push_back(0);
    } else {
        offsets.push_back(src.thickness);
        if (src.nondiffuse_back_reflection) offsets.push_back(-src.thickness);
    }
    std::vector<ProxyFace> faces;
    for (double z : offsets) {
        ProxyFace f;
        const std::string sfx = z > kTiny ? "_f" : z < -kTiny ? "_b" : "";
        f.material = "m_" + src.name + sfx;
        f.surface = src.name + sfx;
        f.offset = z;
        f.thickness = z * 1.00004;
        f.z = z >= 0 ? z * 0.00002 : z * 1.00002;
        f.lo = {-0.5 * src.width, -0.5 * src.height, f.z};
        f.hi = {0.5 * src.width, 0.5 * src.height, f.z};
        faces.push_back(f);
    }
    return faces;
}

std::string proxy_scene_text(const ProxySource& src, const std::vector<ProxyFace>& faces, const std::string& prog) {
    std::string out = "# Produced by: " + prog + " " + std::filesystem::path(src.path).filename().string() + "\n";
    if (!src.material_name.empty() && !src.manufacturer.empty())
        out += "# Material '" + src.material_name + "' by '" + src.manufacturer + "'\n\n";
    for (const ProxyFace& f : faces) {
        out += "void BSDF " + f.material + "\n6 " + fmt("%g", f.thickness) + " " + src.name + ".xml 0 1 0 .\n0\n0\n\n";
        out += f.material + " polygon " + f.surface + "\n0\n0\n12\n";
        const double xs[4] = {f.lo.x, f.hi.x, f.hi.x, f.lo.x};  // counter-clockwise seen from +Z
        const double ys[4] = {f.lo.y, f.lo.y, f.hi.y, f.hi.y};
        for (int i = 0; i < 4; ++i)
            out += "\t" + fmt("%.6e", xs[i]) + "\t" + fmt("%.6e", ys[i]) + "\t" + fmt("%.6e", f.z) + "\n";
        out += "\n";
    }
    return out;
}

// --- packaging --------------------------------------------------------------------------

namespace {

// A tag found in XML text by a plain scan (comments, CDATA, processing
// instructions and declarations are skipped).
struct Tag {
    std::size_t begin = std::string::npos, end = 0;  // [begin, end) covers "<...>"
    std::string qname;                               // as written, prefix included
    bool closing = false, self_closing = false;
    bool found() const { return begin != std::string::npos; }
    std::string prefix() const {
        const std::size_t c = qname.find(':');
        return c == std::string::npos ? std::string() : qname.substr(0, c + 1);
    }
};

std::string local_name(const std::string& q) {
    const std::size_t c = q.find(':');
    return c == std::string::npos ? q : q.substr(c + 1);
}

// The next tag with local name `name` (start or end, as asked) in [from, to).
Tag find_tag(const std::string& text, const std::string& name, bool closing, std::size_t from, std::size_t to) {
    std::size_t i = from;
    while (i < to) {
        const std::size_t lt = text.find('<', i);
        if (lt == std::string::npos || lt >= to) break;
        if (text.compare(lt, 4, "<!--") == 0) {
            const std::size_t e = text.find("-->", lt + 4);
            i = e == std::string::npos ? to : e + 3;
            continue;
        }
        if (text.compare(lt, 9, "<![CDATA[") == 0) {
            const std::size_t e = text.find("]]>", lt + 9);
            i = e == std::string::npos ? to : e + 3;
            continue;
        }
        const std::size_t gt = text.find('>', lt);
        if (gt == std::string::npos) break;
        Tag t;
        std::size_t p = lt + 1;
        if (p < text.size() && (text[p] == '?' || text[p] == '!')) {
            i = gt + 1;
            continue;
        }
        if (p < text.size() && text[p] == '/') {
            t.closing = true;
            ++p;
        }
        std::size_t q = p;
        while (q < gt && !std::isspace((unsigned char)text[q]) && text[q] != '/') ++q;
        t.qname = text.substr(p, q - p);
        t.self_closing = !t.closing && gt > lt && text[gt - 1] == '/';
        t.begin = lt;
        t.end = gt + 1;
        if (t.closing == closing && local_name(t.qname) == name) return t;
        i = gt + 1;
    }
    return Tag{};
}


std::string trim_leading(const std::string& s) {
    const std::size_t b = s.find_first_not_of(" \t\r\n\f\v");
    return b == std::string::npos ? std::string() : s.substr(b);
}

}  // namespace

std::string embed_geometry(const std::string& xml_text, const std::string& source, const std::string& mgf,
                           const std::string& unit_in) {
    const std::string unit = canonical_unit(unit_in);
    if (trim_leading(mgf).empty()) throw InputError(FileLoc{source, 0}, "the geometry to embed is empty");
    // The existing file must be a usable BSDF document (pkgbsdf.md §6 item 3).
    const BsdfDocument before = parse_bsdf_document(xml_text, source);

    const Tag layer = find_tag(xml_text, "Layer", false, 0, xml_text.size());
    if (!layer.found() || layer.self_closing) throw InputError(FileLoc{source, 0}, "no Layer element");
    const Tag layer_end = find_tag(xml_text, "Layer", true, layer.end, xml_text.size());
    if (!layer_end.found()) throw InputError(FileLoc{source, 0}, "unterminated Layer element");
    const std::string p = layer.prefix();
    const std::string block =
        "<" + p + "MGFblock unit=\"" + unit + "\">" + escape_xml_text(mgf) + "</" + p + "MGFblock>";

    std::string out;
    const Tag geo = find_tag(xml_text, "Geometry", false, layer.end, layer_end.begin);
    if (geo.found()) {
        const std::string gp = geo.prefix();
        const std::string open = "<" + gp + "Geometry format=\"MGF\">";
        if (geo.self_closing) {
            out = xml_text.substr(0, geo.begin) + open + block + "</" + gp + "Geometry>" + xml_text.substr(geo.end);
        } else {
            const Tag geo_end = find_tag(xml_text, "Geometry", true, geo.end, layer_end.begin);
            if (!geo_end.found()) throw InputError(FileLoc{source, 0}, "unterminated Geometry element");
            const Tag mb = find_tag(xml_text, "MGFblock", false, geo.end, geo_end.begin);
            std::size_t cut_from = geo.end, cut_to = geo.end;  // the old MGFblock, if any
            if (mb.found()) {
                cut_from = mb.begin;
                if (mb.self_closing) {
                    cut_to = mb.end;
                } else {
                    const Tag mb_end = find_tag(xml_text, "MGFblock", true, mb.end, geo_end.begin);
                    if (!mb_end.found()) throw InputError(FileLoc{source, 0}, "unterminated MGFblock element");
                    cut_to = mb_end.end;
                }
            }
            out = xml_text.substr(0, geo.begin) + open + xml_text.substr(geo.end, cut_from - geo.end) + block +
                  xml_text.substr(cut_to);
        }
    } else {
        // After Material (or at the start of Layer), on its own line with the
        // indentation of the line it follows.
        const Tag mat_end = find_tag(xml_text, "Material", true, layer.end, layer_end.begin);
        const std::size_t at = mat_end.found() ? mat_end.end : layer.end;
        const std::size_t anchor = mat_end.found() ? mat_end.begin : layer.begin;
        const std::size_t line = xml_text.rfind('\n', anchor);
        std::size_t ws = line == std::string::npos ? 0 : line + 1;
        std::string indent;
        while (ws < anchor && (xml_text[ws] == ' ' || xml_text[ws] == '\t')) indent += xml_text[ws++];
        if (!mat_end.found()) indent += '\t';
        out = xml_text.substr(0, at) + "\n" + indent + "<" + p + "Geometry format=\"MGF\">" + block + "</" + p +
              "Geometry>" + xml_text.substr(at);
    }

    // Read back: the same blocks, and the geometry as given.
    const BsdfDocument after = parse_bsdf_document(out, source);
    if (!after.geometry || after.geometry->mgf != trim_leading(mgf) || after.geometry->unit != unit ||
        after.blocks.size() != before.blocks.size())
        throw InputError(FileLoc{source, 0}, "internal error: the packaged file does not read back as written");
    return out;
}

std::string assign_material_fields(const std::string& xml_text, const std::string& source,
                                   const std::vector<std::pair<std::string, std::string>>& fields,
                                   const std::string& unit_in, std::vector<std::string>& warnings) {
    const std::string unit = canonical_unit(unit_in);
    std::string text = xml_text;
    for (const auto& [name, value] : fields) {
        const char* full = material_field_name(name);
        const std::string tag = full ? full : name;
        if (!full) warnings.push_back("unknown material field '" + name + "' added as <" + name + ">");
        if (tag.empty() || tag.find_first_of("<>&\"' \t/=") != std::string::npos)
            throw UsageError("bad material field name '" + name + "'");
        const Tag mat = find_tag(text, "Material", false, 0, text.size());
        if (!mat.found() || mat.self_closing) throw UsageError(source + ": no Material element to assign fields in");
        const Tag mat_end = find_tag(text, "Material", true, mat.end, text.size());
        if (!mat_end.found()) throw InputError(FileLoc{source, 0}, "unterminated Material element");
        const std::string p = mat.prefix();
        const bool dim = tag == "Thickness" || tag == "Width" || tag == "Height";
        const std::string element = "<" + p + tag + (dim ? " unit=\"" + unit + "\"" : std::string()) + ">" +
                                    escape_xml_text(value) + "</" + p + tag + ">";
        const Tag old = find_tag(text, tag, false, mat.end, mat_end.begin);
        if (old.found()) {
            std::size_t to = old.end;
            if (!old.self_closing) {
                const Tag old_end = find_tag(text, tag, true, old.end, mat_end.begin);
                if (!old_end.found()) throw InputError(FileLoc{source, 0}, "unterminated " + tag + " element");
                to = old_end.end;
            }
            text = text.substr(0, old.begin) + element + text.substr(to);
        } else {
            // Appended as the last child, indented one step beyond </Material>.
            std::size_t line = text.rfind('\n', mat_end.begin);
            std::size_t ws = line == std::string::npos ? 0 : line + 1;
            std::string indent;
            while (ws < mat_end.begin && (text[ws] == ' ' || text[ws] == '\t')) indent += text[ws++];
            const bool own_line = ws == mat_end.begin;
            const std::size_t at = own_line && line != std::string::npos ? line : mat_end.begin;
            text = text.substr(0, at) + "\n" + indent + "\t" + element + (own_line ? "" : "\n" + indent) +
                   text.substr(at);
        }
    }
    return text;
}

PackageResult package_geometry(const std::string& xml_text, const std::string& source, const PackageRequest& req) {
    PackageResult r;
    const std::string assigned = assign_material_fields(xml_text, source, req.fields, req.unit, r.warnings);
    r.xml = embed_geometry(assigned, source, req.mgf, req.unit);
    const BsdfDocument doc = parse_bsdf_document(r.xml, source);
    const Bsdf check(doc);  // the packaged file must still be a usable BSDF
    r.width = doc.material.width.value_or(0);
    r.height = doc.material.height.value_or(0);
    r.thickness = doc.material.thickness.value_or(0);
    if (!(r.width > kTiny) || !(r.height > kTiny))
        r.warnings.push_back("the file gives no Width and Height; pkgbsdf needs them for the proxies (-f 'w=..;h=..;t=..')");
    else if (!(r.thickness > kTiny))
        r.warnings.push_back("the file gives no Thickness; the proxies will sit at z = 0 (-f 't=..')");
    return r;
}

std::vector<std::string> check_geometry_box(const GeometrySummary& g, double width, double height, double thickness) {
    std::vector<std::string> w;
    if (g.faces == 0) return w;
    const Vec3 size = g.hi - g.lo;
    const double scale = std::max({width, height, thickness, size.x, size.y, size.z, 1e-9});
    const double tol = 0.01 * scale;
    auto cm = [](double v) { return fmt("%.6g", v); };
    if (std::fabs(g.lo.x + g.hi.x) > tol || std::fabs(g.lo.y + g.hi.y) > tol)
        w.push_back("geometry is not centred on the Z axis (x " + cm(g.lo.x) + " .. " + cm(g.hi.x) + ", y " +
                    cm(g.lo.y) + " .. " + cm(g.hi.y) + " m)");
    if (g.hi.z > tol || g.lo.z < -thickness - tol)
        w.push_back("geometry is not within -thickness <= z <= 0 (z " + cm(g.lo.z) + " .. " + cm(g.hi.z) + " m)");
    // Smaller than the box is fine (slats need not reach its edges); larger is not.
    auto over = [](double size, double dim) { return dim > 0 && size > 1.01 * dim; };
    if (over(size.x, width)) w.push_back("geometry width " + cm(size.x) + " m exceeds Width " + cm(width) + " m");
    if (over(size.y, height)) w.push_back("geometry height " + cm(size.y) + " m exceeds Height " + cm(height) + " m");
    if (over(size.z, thickness))
        w.push_back("geometry depth " + cm(size.z) + " m exceeds Thickness " + cm(thickness) + " m");
    return w;
}


}  // namespace bsdf
