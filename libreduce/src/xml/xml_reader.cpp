#include <libreduce/xml/xml_reader.h>
#include <libreduce/core/keyword.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>

#include <libxml/parser.h>
#include <libxml/tree.h>
#include <libxml/xmlerror.h>

#include <libreduce/tree/tree_text.h>

namespace bsdf {

namespace {

// RAII owners of the libxml2 objects.
struct ParserCtxtDeleter {
    void operator()(xmlParserCtxt* c) const { xmlFreeParserCtxt(c); }
};
struct DocDeleter {
    void operator()(xmlDoc* d) const { xmlFreeDoc(d); }
};
struct XmlCharDeleter {
    void operator()(xmlChar* s) const { xmlFree(s); }
};
using ParserCtxtPtr = std::unique_ptr<xmlParserCtxt, ParserCtxtDeleter>;
using DocPtr = std::unique_ptr<xmlDoc, DocDeleter>;

std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace((unsigned char)s.front())) s.remove_prefix(1);
    while (!s.empty() && std::isspace((unsigned char)s.back())) s.remove_suffix(1);
    return s;
}

// Walks the parsed tree; knows the file name and the line offset of the text
// that was skipped before the first '<'.
class Reader {
public:
    Reader(std::string source, long line_offset) : source_(std::move(source)), line_offset_(line_offset) {}

    FileLoc loc(const xmlNode* n) const { return {source_, n ? xmlGetLineNo(n) + line_offset_ : 0}; }
    FileLoc loc_line(long line) const { return {source_, line}; }
    [[noreturn]] void fail(const xmlNode* n, const std::string& msg) const { throw InputError(loc(n), msg); }

    static bool is(const xmlNode* n, const char* name) {
        return n->type == XML_ELEMENT_NODE && std::strcmp(reinterpret_cast<const char*>(n->name), name) == 0;
    }
    static const xmlNode* child(const xmlNode* parent, const char* name) {
        for (const xmlNode* c = parent->children; c; c = c->next)
            if (is(c, name)) return c;
        return nullptr;
    }
    static std::string text(const xmlNode* n) {
        if (!n) return {};
        std::unique_ptr<xmlChar, XmlCharDeleter> s(xmlNodeGetContent(n));
        return s ? std::string(reinterpret_cast<const char*>(s.get())) : std::string();
    }
    static std::string child_text(const xmlNode* parent, const char* name) {
        return std::string(trim(text(child(parent, name))));
    }
    static std::string attribute(const xmlNode* n, const char* name) {
        std::unique_ptr<xmlChar, XmlCharDeleter> s(xmlGetProp(n, reinterpret_cast<const xmlChar*>(name)));
        return s ? std::string(reinterpret_cast<const char*>(s.get())) : std::string();
    }

    BsdfDocument read(const xmlDoc* doc);

private:
    void read_material(const xmlNode* m, MaterialInfo& mat);
    void read_geometry(const xmlNode* g, BsdfDocument& d);
    KlemsBasis read_basis(const xmlNode* ab);
    const KlemsBasis& find_basis(const BsdfDocument& d, const xmlNode* n, const char* elem);
    void read_wavelength_data(const xmlNode* wd, BsdfDocument& d);
    std::vector<double> parse_numbers(const std::string& text, const xmlNode* at, std::size_t expected,
                                      const std::string& what);

    std::string source_;
    long line_offset_ = 0;
};

// atof semantics (xml-format.md §2.1): leading blanks, trailing garbage ignored.
double atof_text(const std::string& s) { return std::atof(s.c_str()); }

void Reader::read_material(const xmlNode* m, MaterialInfo& mat) {
    bool unit_seen = false;
    for (const xmlNode* c = m->children; c; c = c->next) {
        if (c->type != XML_ELEMENT_NODE) continue;
        const std::string tag = reinterpret_cast<const char*>(c->name);
        const std::string value(trim(text(c)));
        if (tag == "Name") {
            mat.name = value;
        } else if (tag == "Manufacturer") {
            mat.manufacturer = value;
        } else if (tag == "DeviceType") {
            mat.device_type = value;
        } else if (tag == "Thickness" || tag == "Width" || tag == "Height") {
            const std::string unit = attribute(c, "unit");
            const double f = unit.empty() ? 1.0 : unit_factor(unit);
            if (f < 0) fail(c, "unknown unit '" + unit + "' for " + tag);
            if (!unit.empty() && !unit_seen) {
                mat.unit = canonical_unit(unit);
                unit_seen = true;
            }
            if (value.empty()) continue;  // WINDOW files leave Thickness empty
            const double v = atof_text(value) * f;
            if (!std::isfinite(v) || v < 0) fail(c, "negative or invalid dimension '" + value + "' for " + tag);
            (tag == "Thickness" ? mat.thickness : tag == "Width" ? mat.width : mat.height) = v;
        } else {
            mat.other.emplace_back(tag, value);
        }
    }
}

void Reader::read_geometry(const xmlNode* g, BsdfDocument& d) {
    const std::string format = attribute(g, "format");
    if (!format.empty() && !keyword_equals(trim(format), "MGF")) fail(g, "unsupported geometry format '" + format + "'");
    const xmlNode* block = child(g, "MGFblock");
    if (!block) return;  // WINDOW puts slat parameters here; not geometry for us
    std::string mgf = text(block);
    const std::size_t start = mgf.find_first_not_of(" \t\r\n\f\v");
    if (start == std::string::npos) return;
    Geometry geo;
    geo.mgf = mgf.substr(start);
    const std::string unit = attribute(block, "unit");
    if (!unit.empty()) {
        if (!is_unit(unit)) fail(block, "unknown unit '" + unit + "' for MGFblock");
        geo.unit = canonical_unit(unit);
    }
    d.geometry = std::move(geo);
}

KlemsBasis Reader::read_basis(const xmlNode* ab) {
    const std::string name = child_text(ab, "AngleBasisName");
    if (name.empty()) fail(ab, "AngleBasis without AngleBasisName");
    if (const KlemsBasis* b = KlemsBasis::builtin(name)) return *b;  // file definition ignored (§6.1)
    std::vector<double> upper;
    std::vector<int> nphi;
    double prev = 0;
    for (const xmlNode* blk = ab->children; blk; blk = blk->next) {
        if (!is(blk, "AngleBasisBlock")) continue;
        const std::string np = child_text(blk, "nPhis");
        const xmlNode* bounds = child(blk, "ThetaBounds");
        if (np.empty() || !bounds) fail(blk, "AngleBasisBlock without nPhis or ThetaBounds in basis '" + name + "'");
        const std::string lo_text = child_text(bounds, "LowerTheta"), hi_text = child_text(bounds, "UpperTheta");
        if (hi_text.empty()) fail(bounds, "ThetaBounds without UpperTheta in basis '" + name + "'");
        const double lo = atof_text(lo_text), hi = atof_text(hi_text);
        if (!upper.empty() && std::fabs(lo - prev) > 1e-6 * std::max(1.0, std::fabs(prev)))
            fail(blk, "LowerTheta " + lo_text + " does not continue the previous band of basis '" + name + "'");
        upper.push_back(hi);
        nphi.push_back(std::atoi(np.c_str()));
        prev = hi;
    }
    if (upper.size() > 46) fail(ab, "basis '" + name + "' has more than 46 bands");
    try {
        return KlemsBasis(name, upper, nphi);
    } catch (const UsageError& e) {
        fail(ab, e.what());
    }
}

const KlemsBasis& Reader::find_basis(const BsdfDocument& d, const xmlNode* n, const char* elem) {
    const xmlNode* c = child(n, elem);
    const std::string name = c ? std::string(trim(text(c))) : std::string();
    if (name.empty()) fail(n, std::string("missing ") + elem);
    for (const KlemsBasis& b : d.bases)
        if (keyword_equals(b.name(), name)) return b;
    if (const KlemsBasis* b = KlemsBasis::builtin(name)) return *b;
    fail(c, "unknown angle basis '" + name + "'");
}

// Matrix numbers (xml-format.md §8): white space and/or one comma between values.
std::vector<double> Reader::parse_numbers(const std::string& text, const xmlNode* at, std::size_t expected,
                                          const std::string& what) {
    std::vector<double> v;
    v.reserve(expected);
    long line = loc(at).line;
    const char* p = text.c_str();
    const char* end = p + text.size();
    while (true) {
        while (p < end && (std::isspace((unsigned char)*p) || *p == ',')) {
            if (*p == '\n') ++line;
            if (*p == ',' && !v.empty() && p[-1] == ',') throw InputError(loc_line(line), "two commas in " + what);
            ++p;
        }
        if (p >= end) break;
        char* q = nullptr;
        const double x = std::strtod(p, &q);
        const bool delimited = q > p && (q == end || std::isspace((unsigned char)*q) || *q == ',');
        if (!delimited) {
            const char* e = p;
            while (e < end && !std::isspace((unsigned char)*e) && *e != ',') ++e;
            throw InputError(loc_line(line), "not a number: '" + std::string(p, e) + "' in " + what);
        }
        if (std::isnan(x) || std::isinf(x))
            throw InputError(loc_line(line), "NaN or infinite value '" + std::string(p, (const char*)q) + "' in " + what);
        if (x < 0) throw InputError(loc_line(line), "negative value " + std::string(p, (const char*)q) + " in " + what);
        if (v.size() == expected)
            throw InputError(loc_line(line), "more than the " + std::to_string(expected) + " values the basis needs in " + what);
        v.push_back(x);
        p = q;
    }
    if (v.size() != expected)
        throw InputError(loc(at), "found " + std::to_string(v.size()) + " values, the basis needs " +
                                      std::to_string(expected) + " in " + what);
    return v;
}

void Reader::read_wavelength_data(const xmlNode* wd, BsdfDocument& d) {
    const xmlNode* wl = child(wd, "Wavelength");
    const std::string wavelength = wl ? std::string(trim(text(wl))) : std::string();
    const Spectrum spectrum = parse_spectrum(wavelength);
    const std::string source_spectrum = child_text(wd, "SourceSpectrum");
    const std::string detector_spectrum = child_text(wd, "DetectorSpectrum");
    for (const xmlNode* blk = wd->children; blk; blk = blk->next) {
        if (!is(blk, "WavelengthDataBlock")) continue;
        const std::string dir_text = child_text(blk, "WavelengthDataDirection");
        const auto dir = parse_direction(dir_text);
        if (!dir) continue;  // "Absorbed Front" and the like are not ours (§5.1)
        const xmlNode* sd = child(blk, "ScatteringData");
        const std::string data = text(sd);
        // Radiance reads only these spectra; a block of another spectrum with no
        // data is tolerated and dropped.
        const bool used = spectrum == Spectrum::Visible || spectrum == Spectrum::CieX || spectrum == Spectrum::CieY ||
                          spectrum == Spectrum::CieZ || spectrum == Spectrum::CieU || spectrum == Spectrum::CieV;
        if (!sd || trim(data).empty()) {
            if (!used) continue;
            fail(sd ? sd : blk, "no ScatteringData for " + dir_text + " (" + wavelength + ")");
        }
        DataBlock b;
        b.direction = *dir;
        b.spectrum = spectrum;
        b.wavelength = wavelength;
        b.source_spectrum = source_spectrum;
        b.detector_spectrum = detector_spectrum;
        b.loc = loc(sd);
        const std::string what = std::string(direction_name(*dir)) + " (" + wavelength + ")";
        if (is_tree(d.structure)) {
            const std::string basis = child_text(blk, "AngleBasis");
            if (basis.empty()) fail(blk, "missing AngleBasis for tensor tree " + what);
            if (!keyword_equals(basis, "LBNL/Shirley-Chiu"))
                fail(child(blk, "AngleBasis"), "unsupported tensor-tree AngleBasis '" + basis + "'");
            b.data = decode_tree(data, d.rank(), loc(sd));
        } else {
            const KlemsBasis& in = find_basis(d, blk, "ColumnAngleBasis");
            const KlemsBasis& out = find_basis(d, blk, "RowAngleBasis");
            const std::size_t ni = in.size(), no = out.size();
            std::vector<double> v = parse_numbers(data, sd, ni * no, what);
            KlemsMatrix m{in, out, {}};
            if (d.structure == DataStructure::Columns) {
                m.values = std::move(v);  // k = o*Ninc + i already
            } else {
                m.values.assign(ni * no, 0.0);  // Rows: k = i*Nout + o
                for (std::size_t i = 0; i < ni; ++i)
                    for (std::size_t o = 0; o < no; ++o) m.values[o * ni + i] = v[i * no + o];
            }
            b.data = std::move(m);
        }
        d.blocks.push_back(std::move(b));
    }
}

BsdfDocument Reader::read(const xmlDoc* doc) {
    BsdfDocument d;
    d.source = source_;
    const xmlNode* root = xmlDocGetRootElement(doc);
    for (const xmlNode* c = doc->children; c; c = c->next)
        if (c->type == XML_COMMENT_NODE) d.comments.emplace_back(trim(text(c)));
    if (!root || !is(root, "WindowElement"))
        fail(root, std::string("not a BSDF file: root element is '") +
                       (root ? reinterpret_cast<const char*>(root->name) : "") + "', not WindowElement");
    if (const xmlNode* ft = child(root, "FileType")) {
        const std::string t(trim(text(ft)));
        if (t != "BSDF") fail(ft, "not a BSDF file: FileType is '" + t + "'");
    }
    const xmlNode* optical = child(root, "Optical");
    if (!optical) fail(root, "not a BSDF file: no Optical element");
    const xmlNode* layer = child(optical, "Layer");
    if (!layer) fail(optical, "not a BSDF file: no Layer element");
    if (const xmlNode* m = child(layer, "Material")) read_material(m, d.material);
    if (const xmlNode* g = child(layer, "Geometry")) read_geometry(g, d);
    const xmlNode* def = child(layer, "DataDefinition");
    if (!def) fail(layer, "no DataDefinition");
    const xmlNode* ids = child(def, "IncidentDataStructure");
    const std::string structure = ids ? std::string(trim(text(ids))) : std::string();
    if (structure.empty()) fail(ids ? ids : def, "missing IncidentDataStructure");
    const auto s = parse_structure(structure);
    if (!s) fail(ids, "unsupported IncidentDataStructure '" + structure + "'");
    d.structure = *s;
    for (const xmlNode* c = def->children; c; c = c->next) {
        if (!is(c, "AngleBasis")) continue;
        KlemsBasis b = read_basis(c);
        bool known = false;
        for (const KlemsBasis& e : d.bases) known = known || keyword_equals(e.name(), b.name());
        if (!known) d.bases.push_back(std::move(b));
    }
    for (const xmlNode* c = layer->children; c; c = c->next)
        if (is(c, "WavelengthData")) read_wavelength_data(c, d);
    return d;
}

}  // namespace

BsdfDocument parse_bsdf_document(std::string_view text, const std::string& source) {
    // Byte order mark and stray text before the first '<' (xml-format.md; MANIFEST
    // "xml-quirks"): skipped, with the lines they held counted for messages.
    if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
    const std::size_t lt = text.find('<');
    if (lt == std::string_view::npos) throw InputError(FileLoc{source, 1}, "not an XML file (no '<' found)");
    const long line_offset = long(std::count(text.begin(), text.begin() + lt, '\n'));
    text.remove_prefix(lt);
    if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);

    ParserCtxtPtr ctxt(xmlNewParserCtxt());
    if (!ctxt) throw InputError(FileLoc{source, 0}, "cannot create XML parser");
    const int options = XML_PARSE_NONET | XML_PARSE_HUGE | XML_PARSE_BIG_LINES | XML_PARSE_NOERROR |
                        XML_PARSE_NOWARNING | XML_PARSE_NOCDATA;
    DocPtr doc(xmlCtxtReadMemory(ctxt.get(), text.data(), int(text.size()), source.c_str(), nullptr, options));
    if (!doc || !ctxt->wellFormed) {
        const xmlError* e = &ctxt->lastError;
        std::string msg = (e && e->message) ? std::string(trim(e->message)) : std::string("malformed XML");
        const long line = (e && e->line > 0) ? e->line + line_offset : 0;
        throw InputError(FileLoc{source, line}, "malformed XML: " + msg);
    }
    Reader reader(source, line_offset);
    return reader.read(doc.get());
}

BsdfDocument read_bsdf_document(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw InputError(FileLoc{path, 0}, std::string("cannot open file: ") + std::strerror(errno));
    std::string text;
    char buf[1 << 16];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    const bool bad = std::ferror(f);
    std::fclose(f);
    if (bad) throw InputError(FileLoc{path, 0}, "read error");
    return parse_bsdf_document(text, path);
}

}  // namespace bsdf
