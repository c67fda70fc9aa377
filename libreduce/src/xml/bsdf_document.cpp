#include <libreduce/xml/bsdf_document.h>
#include <libreduce/core/keyword.h>

#include <cctype>
#include <cmath>
#include <cstdio>

namespace bsdf {

namespace {

constexpr BlockDirection kDirections[] = {BlockDirection::TransmissionFront, BlockDirection::TransmissionBack,
                                          BlockDirection::ReflectionFront, BlockDirection::ReflectionBack};

}  // namespace

std::string_view direction_name(BlockDirection d) {
    switch (d) {
        case BlockDirection::TransmissionFront: return "Transmission Front";
        case BlockDirection::TransmissionBack: return "Transmission Back";
        case BlockDirection::ReflectionFront: return "Reflection Front";
        case BlockDirection::ReflectionBack: return "Reflection Back";
    }
    return "";
}

std::optional<BlockDirection> parse_direction(std::string_view text) {
    for (BlockDirection d : kDirections)
        if (keyword_equals(text, direction_name(d))) return d;
    return std::nullopt;
}

// WINDOW "Front" is the exterior (-Z) side (xml-format.md §5.1).
int incident_side(BlockDirection d) {
    return (d == BlockDirection::TransmissionFront || d == BlockDirection::ReflectionFront) ? -1 : +1;
}
int exiting_side(BlockDirection d) {
    switch (d) {
        case BlockDirection::TransmissionFront: return +1;
        case BlockDirection::TransmissionBack: return -1;
        case BlockDirection::ReflectionFront: return -1;
        case BlockDirection::ReflectionBack: return +1;
    }
    return 1;
}

Spectrum parse_spectrum(std::string_view t) {
    if (keyword_equals(t, "Visible")) return Spectrum::Visible;
    if (keyword_equals(t, "Solar")) return Spectrum::Solar;
    if (keyword_equals(t, "NIR")) return Spectrum::NIR;
    if (keyword_equals(t, "CIE-X")) return Spectrum::CieX;
    if (keyword_equals(t, "CIE-Y")) return Spectrum::CieY;
    if (keyword_equals(t, "CIE-Z")) return Spectrum::CieZ;
    if (keyword_equals(t, "CIE-u")) return Spectrum::CieU;
    if (keyword_equals(t, "CIE-v")) return Spectrum::CieV;
    return Spectrum::Other;
}

std::string_view spectrum_keyword(Spectrum s) {
    switch (s) {
        case Spectrum::Visible: return "Visible";
        case Spectrum::Solar: return "Solar";
        case Spectrum::NIR: return "NIR";
        case Spectrum::CieX: return "CIE-X";
        case Spectrum::CieY: return "CIE-Y";
        case Spectrum::CieZ: return "CIE-Z";
        case Spectrum::CieU: return "CIE-u";
        case Spectrum::CieV: return "CIE-v";
        case Spectrum::Other: return "";
    }
    return "";
}

std::string_view structure_name(DataStructure s) {
    switch (s) {
        case DataStructure::Columns: return "Columns";
        case DataStructure::Rows: return "Rows";
        case DataStructure::TensorTree3: return "TensorTree3";
        case DataStructure::TensorTree4: return "TensorTree4";
    }
    return "";
}

std::optional<DataStructure> parse_structure(std::string_view t) {
    for (DataStructure s : {DataStructure::Columns, DataStructure::Rows, DataStructure::TensorTree3,
                            DataStructure::TensorTree4})
        if (keyword_equals(t, structure_name(s))) return s;
    return std::nullopt;
}

double unit_factor(std::string_view u) {
    if (keyword_equals(u, "meter")) return 1.0;
    if (keyword_equals(u, "foot")) return 0.3048;
    if (keyword_equals(u, "inch")) return 0.0254;
    if (keyword_equals(u, "centimeter")) return 0.01;
    if (keyword_equals(u, "millimeter")) return 0.001;
    return -1.0;
}

bool is_unit(std::string_view u) { return unit_factor(u) > 0; }

std::string canonical_unit(std::string_view u) {
    if (!is_unit(u))
        throw UsageError("unknown unit '" + std::string(u) + "' (meter, foot, inch, centimeter, millimeter)");
    std::string s(u);
    for (char& c : s) c = char(std::tolower((unsigned char)c));
    return s;
}

std::string Geometry::mgf_in_metres() const {
    const double f = unit_factor(unit);
    if (f >= 0.99 && f <= 1.01) return mgf;
    char buf[64];
    std::snprintf(buf, sizeof buf, "xf -s %.5f\n", f);
    return buf + mgf + "\nxf\n";
}

const DataBlock* BsdfDocument::find(BlockDirection d, Spectrum s) const {
    const DataBlock* found = nullptr;
    for (const DataBlock& b : blocks)
        if (b.direction == d && b.spectrum == s) found = &b;
    return found;
}

double klems_relative_rms(const KlemsMatrix& a, const KlemsMatrix& ref) {
    double num = 0, den = 0;
    for (int o = 0; o < ref.exiting.size(); ++o)
        for (int i = 0; i < ref.incident.size(); ++i) {
            const double w = ref.exiting.lambda(o) * ref.incident.lambda(i), d = a.at(o, i) - ref.at(o, i);
            num += w * d * d;
            den += w * ref.at(o, i) * ref.at(o, i);
        }
    return den > 0 ? std::sqrt(num / den) : 0.0;
}

}  // namespace bsdf
