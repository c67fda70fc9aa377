#include <libreduce/xml/xml_writer.h>
#include <libreduce/core/keyword.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <vector>

#include <libreduce/core/output_file.h>
#include <libreduce/tree/tree_text.h>

namespace bsdf {

std::string escape_xml_text(std::string_view s) {
    std::string r;
    r.reserve(s.size());
    for (char c : s) {
        switch (c) {
            case '&': r += "&amp;"; break;
            case '<': r += "&lt;"; break;
            case '>': r += "&gt;"; break;
            case '\r': r += "&#xD;"; break;
            default: r += c;
        }
    }
    return r;
}

const char* material_field_name(std::string_view name) {
    static const std::pair<const char*, const char*> kNick[] = {
        {"m", "Manufacturer"},   {"n", "Name"},         {"d", "DeviceType"},     {"c", "ThermalConductivity"},
        {"ef", "EmissivityFront"}, {"eb", "EmissivityBack"}, {"tir", "TIR"},
        {"eo", "EffectiveOpennessFraction"}, {"t", "Thickness"}, {"h", "Height"}, {"w", "Width"},
        // Ours (not wrapBSDF's): WINDOW's air permeability of a shading layer.
        {"pf", "PermeabilityFactor"}};
    for (const auto& [nick, full] : kNick)
        if (keyword_equals(name, nick) || keyword_equals(name, full)) return full;
    return nullptr;
}

namespace {

// %g, as wrapBSDF prints basis bounds.
std::string fmt_g(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

// Perl's default number formatting (up to 15 significant digits), as genBSDF
// passes dimensions to wrapBSDF.
std::string fmt_15g(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.15g", v);
    return buf;
}

std::string shortest(double v) {
    char buf[64];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}
std::string shortest(float v) {
    char buf[64];
    return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// The Material children of a template and wrapBSDF's -f rules (§10).
struct MaterialField {
    std::string tag, text;
    bool has_unit = false;
};

class MaterialBuilder {
public:
    MaterialBuilder(bool window6, std::string unit) : unit_(std::move(unit)) {
        if (window6)
            fields_ = {{"Name", ""},          {"Manufacturer", ""},
                       {"Thickness", ""},     {"DeviceType", "Other"},
                       {"ThermalConductivity", "1"}, {"EmissivityFront", "0.9"},
                       {"EmissivityBack", "0.9"},    {"TIR", "0.1"},
                       {"EffectiveOpennessFraction", "0.05"}};
        else
            fields_ = {{"Name", "Name"}, {"Manufacturer", "Manufacturer"}, {"DeviceType", "Other"}};
    }

    void assign(const std::string& name, const std::string& value, std::vector<std::string>& warnings) {
        const char* full = material_field_name(name);
        std::string tag = full ? full : name;
        if (!full) warnings.push_back("unknown material field '" + name + "' added as <" + name + ">");
        assigned_.push_back(tag);
        const bool dim = tag == "Thickness" || tag == "Width" || tag == "Height";
        for (MaterialField& f : fields_) {
            if (f.tag == tag) {
                f.text = value;
                f.has_unit = f.has_unit || dim;
                return;
            }
        }
        fields_.push_back({tag, value, dim});
    }
    bool was_assigned(const char* tag) const {
        for (const std::string& t : assigned_)
            if (t == tag) return true;
        return false;
    }
    void write(std::ostream& os) const {
        os << "\t<Material>\n";
        for (const MaterialField& f : fields_) {
            os << "\t\t<" << f.tag;
            if (f.has_unit) os << " unit=\"" << unit_ << "\"";
            os << ">" << escape_xml_text(f.text) << "</" << f.tag << ">\n";
        }
        os << "\t</Material>\n";
    }

private:
    std::string unit_;
    std::vector<MaterialField> fields_;
    std::vector<std::string> assigned_;
};

// Shortest-round-trip tree text in the reducer's layout.
void emit_exact(const TensorTree& t, const TensorTree::Node& node, int depth, std::ostream& os) {
    os << std::string(4 * depth, ' ') << '{';
    if (node.is_branch()) {
        os << '\n';
        for (int c = 0; c < t.fanout(); ++c) emit_exact(t, t.nodes()[node.first + c], depth + 1, os);
        os << std::string(4 * depth, ' ') << "}\n";
    } else {
        const std::size_t cnt = std::size_t(1) << (std::size_t(node.log2_res) * t.rank());
        for (std::size_t k = 0; k < cnt; ++k) os << ' ' << shortest(t.values()[node.first + k]);
        os << " }\n";
    }
}

// WriteConfig::compact_trees: a branch as "{" and "}" lines, a leaf on one line
// as "{v v ... v}", no indentation, values as "%.6g" (std::to_chars general,
// precision 6: the same text, without the locale). Radiance's reader takes a
// brace next to a number (bsdf_t.c load_tree_data: fskip stops at the brace),
// as decode_tree does. Iterative: fine trees are deep and large.
void emit_compact(const TensorTree& t, std::ostream& os) {
    if (t.empty()) return;
    std::string buf;
    auto flush = [&] {
        os.write(buf.data(), std::streamsize(buf.size()));
        buf.clear();
    };
    struct Frame {
        std::uint32_t first;
        int next;
    };
    std::vector<Frame> stack;
    auto leaf = [&](const TensorTree::Node& n) {
        const std::size_t cnt = std::size_t(1) << (std::size_t(n.log2_res) * t.rank());
        buf += '{';
        char num[32];
        for (std::size_t k = 0; k < cnt; ++k) {
            const auto r = std::to_chars(num, num + sizeof num, t.values()[n.first + k], std::chars_format::general, 6);
            if (k > 0) buf += ' ';
            buf.append(num, r.ptr);
        }
        buf += "}\n";
        if (buf.size() > (1u << 20)) flush();
    };
    const TensorTree::Node& root = t.nodes()[0];
    if (!root.is_branch()) {
        leaf(root);
    } else {
        buf += "{\n";
        stack.push_back({root.first, 0});
        while (!stack.empty()) {
            Frame& f = stack.back();
            if (f.next == t.fanout()) {
                buf += "}\n";
                stack.pop_back();
                continue;
            }
            const TensorTree::Node& n = t.nodes()[f.first + std::uint32_t(f.next++)];
            if (n.is_branch()) {
                buf += "{\n";
                stack.push_back({n.first, 0});
            } else {
                leaf(n);
            }
        }
    }
    flush();
}

void write_basis(std::ostream& os, const KlemsBasis& b) {
    os << "\t\t<AngleBasis>\n";
    os << "\t\t\t<AngleBasisName>" << escape_xml_text(b.name()) << "</AngleBasisName>\n";
    for (int k = 0; k < b.band_count(); ++k) {
        const KlemsBand& band = b.band(k);
        os << "\t\t\t<AngleBasisBlock>\n"
           << "\t\t\t\t<Theta>" << fmt_g(band.theta_centre()) << "</Theta>\n"
           << "\t\t\t\t<nPhis>" << band.nphi << "</nPhis>\n"
           << "\t\t\t\t<ThetaBounds>\n"
           << "\t\t\t\t\t<LowerTheta>" << fmt_g(band.theta_lo) << "</LowerTheta>\n"
           << "\t\t\t\t\t<UpperTheta>" << fmt_g(band.theta_hi) << "</UpperTheta>\n"
           << "\t\t\t\t</ThetaBounds>\n"
           << "\t\t\t</AngleBasisBlock>\n";
    }
    os << "\t\t\t</AngleBasis>\n";  // three tabs: the reference's quirk (§6.1)
}

// <Wavelength>, SourceSpectrum and DetectorSpectrum lines by spectrum (§7.2).
void write_spectrum_header(std::ostream& os, const DataBlock& b) {
    std::string wl, src = "CIE Illuminant D65 1nm.ssp", det;
    bool has_det = true;
    switch (b.spectrum) {
        case Spectrum::Visible:
        case Spectrum::CieY: wl = "Visible"; det = "ASTM E308 1931 Y.dsp"; break;
        case Spectrum::CieX: wl = "CIE-X"; det = "ASTM E308 1931 X.dsp"; break;
        case Spectrum::CieZ: wl = "CIE-Z"; det = "ASTM E308 1931 Z.dsp"; break;
        case Spectrum::CieU: wl = "CIE-u"; has_det = false; break;
        case Spectrum::CieV: wl = "CIE-v"; has_det = false; break;
        case Spectrum::Solar: wl = "Solar"; det = "None"; break;
        case Spectrum::NIR: wl = "NIR"; src = det = "PLACE_HOLDER"; break;
        case Spectrum::Other: {
            // A detector file name.ext: the text before the last '.' (§7.2).
            det = b.detector_spectrum.empty() ? b.wavelength : b.detector_spectrum;
            wl = b.wavelength;
            if (wl.empty()) {
                const std::size_t dot = det.rfind('.');
                wl = dot == std::string::npos ? det : det.substr(0, dot);
            }
            break;
        }
    }
    // Labels a block carries (read from a file, or set by genbsdf) replace these.
    if (b.spectrum != Spectrum::Other) {
        if (!b.source_spectrum.empty()) src = b.source_spectrum;
        if (!b.detector_spectrum.empty()) {
            det = b.detector_spectrum;
            has_det = true;
        }
    }
    os << "\t\t<LayerNumber>System</LayerNumber>\n"
       << "\t\t<Wavelength unit=\"Integral\">" << escape_xml_text(wl) << "</Wavelength>\n"
       << "\t\t<SourceSpectrum>" << escape_xml_text(src) << "</SourceSpectrum>\n";
    if (has_det) os << "\t\t<DetectorSpectrum>" << escape_xml_text(det) << "</DetectorSpectrum>\n";
}

void write_block(std::ostream& os, const DataBlock& b, bool exact, bool compact) {
    os << "\t<WavelengthData>\n";
    write_spectrum_header(os, b);
    os << "\t\t<WavelengthDataBlock>\n"
       << "\t\t\t<WavelengthDataDirection>" << direction_name(b.direction) << "</WavelengthDataDirection>\n";
    if (b.is_matrix()) {
        const KlemsMatrix& m = b.matrix();
        os << "\t\t\t<ColumnAngleBasis>" << escape_xml_text(m.incident.name()) << "</ColumnAngleBasis>\n"
           << "\t\t\t<RowAngleBasis>" << escape_xml_text(m.exiting.name()) << "</RowAngleBasis>\n";
    } else {
        os << "\t\t\t<AngleBasis>LBNL/Shirley-Chiu</AngleBasis>\n";
    }
    os << "\t\t\t<ScatteringDataType>BTDF</ScatteringDataType>\n"
       << "\t\t\t<ScatteringData>\n";
    if (b.is_matrix()) {
        const KlemsMatrix& m = b.matrix();
        const int ni = m.incident.size(), no = m.exiting.size();
        std::string line;
        char buf[64];
        for (int o = 0; o < no; ++o) {
            line.clear();
            for (int i = 0; i < ni; ++i) {
                const double v = std::max(0.0, m.at(o, i));
                if (exact) {
                    line += ' ';
                    line += shortest(v);
                } else {
                    line.append(buf, std::size_t(std::snprintf(buf, sizeof buf, " %.3e", v)));
                }
            }
            line += '\n';
            os << line;
        }
    } else if (exact) {
        if (!b.tree().empty()) emit_exact(b.tree(), b.tree().nodes()[0], 0, os);
    } else if (compact) {
        emit_compact(b.tree(), os);
    } else {
        os << encode_tree(b.tree());
    }
    os << "\t\t\t</ScatteringData>\n"
       << "\t\t</WavelengthDataBlock>\n"
       << "\t</WavelengthData>\n";
}

}  // namespace

std::vector<std::pair<std::string, std::string>> parse_field_assignments(std::string_view spec) {
    std::vector<std::pair<std::string, std::string>> out;
    std::size_t p = 0;
    while (p < spec.size()) {
        while (p < spec.size() && (spec[p] == ' ' || spec[p] == '\t')) ++p;
        if (p >= spec.size()) break;
        std::size_t e = p;
        while (e < spec.size() && spec[e] != '=' && spec[e] != ' ' && spec[e] != '\t' && spec[e] != ';') ++e;
        const std::string name(spec.substr(p, e - p));
        while (e < spec.size() && (spec[e] == ' ' || spec[e] == '\t')) ++e;
        if (e >= spec.size() || spec[e] != '=') {
            if (name.empty() && e < spec.size() && spec[e] == ';') { p = e + 1; continue; }
            throw UsageError("field assignment '" + std::string(spec.substr(p)) + "' lacks '='");
        }
        const std::size_t v = e + 1;
        std::size_t semi = spec.find(';', v);
        if (semi == std::string_view::npos) semi = spec.size();
        out.emplace_back(name, std::string(spec.substr(v, semi - v)));
        p = semi + 1;
    }
    return out;
}

namespace {

// The comments to write: the document's (if kept), then the configuration's.
// wrapBSDF rejects a comment holding "-->" (xml-format.md §10). XML 1.0 §2.5 also
// forbids any other "--" and a final '-', which wrapBSDF would write as they
// are: command lines quoted in comments ("--centre") get a blank between such
// hyphens instead.
std::vector<std::string> safe_comments(const BsdfDocument& doc, const WriteConfig& config) {
    std::vector<std::string> comments;
    if (config.keep_document_comments) comments = doc.comments;
    comments.insert(comments.end(), config.comments.begin(), config.comments.end());
    for (const std::string& c : comments)
        if (c.find("-->") != std::string::npos) throw UsageError("comment contains '-->': " + c);
    for (std::string& c : comments) {
        std::string safe;
        for (char ch : c) {
            if (ch == '-' && !safe.empty() && safe.back() == '-') safe += ' ';
            safe += ch;
        }
        if (!safe.empty() && safe.back() == '-') safe += ' ';
        c = std::move(safe);
    }
    return comments;
}

}  // namespace

std::vector<std::string> write_bsdf_document(std::ostream& os, const BsdfDocument& doc, const WriteConfig& config) {
    std::vector<std::string> warnings;
    if (doc.blocks.empty()) throw UsageError("BSDF document has no data blocks to write");
    const bool tree = is_tree(doc.structure);
    for (const DataBlock& b : doc.blocks)
        if (b.is_matrix() == tree)
            throw UsageError("BSDF document mixes Klems matrices and tensor trees");
    const std::string unit = canonical_unit(config.unit.empty() ? doc.material.unit : config.unit);

    const std::vector<std::string> comments = safe_comments(doc, config);

    // Material: template, then the document's own values, then -f (later wins).
    MaterialBuilder mat(config.window6, unit);
    const MaterialInfo& m = doc.material;
    if (!m.name.empty()) mat.assign("Name", m.name, warnings);
    if (!m.manufacturer.empty()) mat.assign("Manufacturer", m.manufacturer, warnings);
    if (!m.device_type.empty()) mat.assign("DeviceType", m.device_type, warnings);
    for (const auto& [tag, text] : m.other) mat.assign(tag, text, warnings);
    const double f = unit_factor(unit);
    if (m.thickness) mat.assign("Thickness", fmt_15g(*m.thickness / f), warnings);
    if (m.width) mat.assign("Width", fmt_15g(*m.width / f), warnings);
    if (m.height) mat.assign("Height", fmt_15g(*m.height / f), warnings);
    for (const auto& [name, value] : config.fields) mat.assign(name, value, warnings);
    if (config.window6) {
        for (const char* tag : {"Manufacturer", "Name", "Thickness"})
            if (!mat.was_assigned(tag)) warnings.push_back(std::string("WINDOW 6 field ") + tag + " not assigned");
    }

    os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    for (const std::string& c : comments) os << "<!-- " << c << " -->\n";
    os << "<WindowElement xmlns=\"http://windows.lbl.gov\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
          "xsi:schemaLocation=\"http://windows.lbl.gov/BSDF-v1.4.xsd\">\n"
       << "<WindowElementType>System</WindowElementType>\n"
       << "<FileType>BSDF</FileType>\n"
       << "<Optical>\n"
       << "<Layer>\n";
    mat.write(os);
    if (doc.geometry && !doc.geometry->mgf.empty()) {
        os << "\t<Geometry format=\"MGF\"><MGFblock unit=\"" << canonical_unit(doc.geometry->unit) << "\">" << escape_xml_text(doc.geometry->mgf)
           << "</MGFblock></Geometry>\n";
    } else {
        os << "\t<Geometry></Geometry>\n";
    }
    os << "\t<DataDefinition>\n";
    if (tree) {
        os << "\t\t<IncidentDataStructure>" << structure_name(doc.structure) << "</IncidentDataStructure>\n";
    } else {
        os << "\t\t<IncidentDataStructure>Columns</IncidentDataStructure>\n";
        std::vector<const KlemsBasis*> listed;
        auto list = [&](const KlemsBasis& b) {
            for (const KlemsBasis* l : listed)
                if (keyword_equals(l->name(), b.name())) return;
            listed.push_back(&b);
        };
        for (const DataBlock& b : doc.blocks) {
            list(b.matrix().incident);
            list(b.matrix().exiting);
        }
        for (const KlemsBasis* b : listed) write_basis(os, *b);
    }
    os << "\t</DataDefinition>\n";
    for (const DataBlock& b : doc.blocks) write_block(os, b, config.exact_values, config.compact_trees);
    os << "</Layer>\n</Optical>\n</WindowElement>\n";
    return warnings;
}

std::string bsdf_document_to_string(const BsdfDocument& doc, const WriteConfig& config) {
    std::ostringstream s;
    write_bsdf_document(s, doc, config);
    return s.str();
}

std::vector<std::string> write_bsdf_document(std::FILE* out, const BsdfDocument& doc, const WriteConfig& config) {
    std::ostringstream s;
    auto warnings = write_bsdf_document(s, doc, config);
    const std::string text = s.str();
    if (std::fwrite(text.data(), 1, text.size(), out) != text.size())
        throw InputError(FileLoc{}, std::string("write error: ") + std::strerror(errno));
    return warnings;
}

std::vector<std::string> write_bsdf_document_file(const std::string& path, const BsdfDocument& doc,
                                                  const WriteConfig& config) {
    std::ostringstream s;
    auto warnings = write_bsdf_document(s, doc, config);
    write_output_file(path, s.str());
    return warnings;
}

}  // namespace bsdf
