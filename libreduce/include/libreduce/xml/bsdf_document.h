// The BSDF document: what a WINDOW 6 / Radiance BSDF XML file holds
// (spec/xml-format.md §2-9), independent of XML syntax. xml_reader.h fills it,
// xml_writer.h prints it, bsdf.h turns it into something that can be evaluated.
//
// Conventions: lengths are in metres. Block directions keep the WINDOW 6 names of
// the file; Radiance swaps front and back (xml-format.md §5.1):
//   Transmission Front = Radiance tb (light arrives on -Z, leaves on +Z)
//   Transmission Back  = Radiance tf (arrives on +Z, leaves on -Z)
//   Reflection Front   = Radiance rb (arrives and leaves on -Z)
//   Reflection Back    = Radiance rf (arrives and leaves on +Z)
// Values are BSDFs in 1/sr (matrices and Y trees) or chromaticities (u', v' trees).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <libreduce/core/error.h>
#include <libreduce/basis/klems_basis.h>
#include <libreduce/tree/tensor_tree.h>

namespace bsdf {

enum class BlockDirection { TransmissionFront, TransmissionBack, ReflectionFront, ReflectionBack };

// "Transmission Front" etc.; parse is case-insensitive on the whole string.
std::string_view direction_name(BlockDirection d);
std::optional<BlockDirection> parse_direction(std::string_view text);

// Side of the incident light (+1 = +Z = Radiance front) and whether the block is
// a transmission.
int incident_side(BlockDirection d);
int exiting_side(BlockDirection d);
inline bool is_transmission(BlockDirection d) {
    return d == BlockDirection::TransmissionFront || d == BlockDirection::TransmissionBack;
}

// The spectral band of a block (the Wavelength element).
enum class Spectrum { Visible, Solar, NIR, CieX, CieY, CieZ, CieU, CieV, Other };
Spectrum parse_spectrum(std::string_view text);  // case-insensitive
// The keyword written in <Wavelength> ("Visible", "CIE-X", ...; Other: "").
std::string_view spectrum_keyword(Spectrum s);

enum class DataStructure { Columns, Rows, TensorTree3, TensorTree4 };
std::string_view structure_name(DataStructure s);
std::optional<DataStructure> parse_structure(std::string_view text);  // case-insensitive
inline bool is_tree(DataStructure s) { return s == DataStructure::TensorTree3 || s == DataStructure::TensorTree4; }

// Length units (xml-format.md §3), factor to metres; -1 for an unknown name.
double unit_factor(std::string_view unit);  // case-insensitive
// True for meter|foot|inch|centimeter|millimeter (any case).
bool is_unit(std::string_view unit);
// The unit's lower-case name; throws UsageError naming the five units otherwise.
std::string canonical_unit(std::string_view unit);

// A Klems matrix: M[o][i], o = exiting patch (row), i = incident patch (column),
// stored as values[o * incident.size() + i] whatever the file's order.
struct KlemsMatrix {
    KlemsBasis incident, exiting;
    std::vector<double> values;
    double at(int o, int i) const { return values[std::size_t(o) * incident.size() + i]; }
    double& at(int o, int i) { return values[std::size_t(o) * incident.size() + i]; }
};

// Relative RMS difference of a from ref, each (out, in) pair weighted by both
// patches' lambdas: sqrt(sum (a - ref)^2 lambda_o lambda_i / sum ref^2 lambda_o
// lambda_i), the F_rms of a against ref (0 for an all-zero ref). The matrices
// must have the same size.
double klems_relative_rms(const KlemsMatrix& a, const KlemsMatrix& ref);

// One WavelengthDataBlock with the spectrum of its WavelengthData.
struct DataBlock {
    BlockDirection direction = BlockDirection::TransmissionFront;
    Spectrum spectrum = Spectrum::Visible;
    std::string wavelength;          // the <Wavelength> text as in the file ("Visible")
    std::string source_spectrum;     // SourceSpectrum / DetectorSpectrum (informative)
    std::string detector_spectrum;
    std::variant<KlemsMatrix, TensorTree> data;
    FileLoc loc;                     // where the block was read (empty when built in memory)

    bool is_matrix() const { return std::holds_alternative<KlemsMatrix>(data); }
    const KlemsMatrix& matrix() const { return std::get<KlemsMatrix>(data); }
    const TensorTree& tree() const { return std::get<TensorTree>(data); }
};

// The Material element of a BSDF file (named apart from libgen's scattering
// Material so that code can use both).
struct MaterialInfo {
    std::string name, manufacturer, device_type;
    // Dimensions in metres; absent when the file does not give them.
    std::optional<double> thickness, width, height;
    // The unit the dimensions were given in ("meter" when absent); used again
    // when the document is written without an explicit unit.
    std::string unit = "meter";
    // Other Material children in file order (ThermalConductivity, ...), text as is.
    std::vector<std::pair<std::string, std::string>> other;
};

// Embedded MGF geometry (xml-format.md §4): the MGFblock text verbatim and its unit.
struct Geometry {
    std::string mgf;
    std::string unit = "meter";
    // The text as Radiance stores it: wrapped in "xf -s <f>" when the unit is not
    // (about) metres, so that the MGF is in metres.
    std::string mgf_in_metres() const;
};

struct BsdfDocument {
    std::string source;              // file name (for messages)
    DataStructure structure = DataStructure::Columns;
    MaterialInfo material;
    std::optional<Geometry> geometry;
    std::vector<KlemsBasis> bases;   // AngleBasis definitions listed in the file
    std::vector<DataBlock> blocks;   // in document order
    std::vector<std::string> comments;  // top-level XML comments ("Created by: ...")

    int rank() const { return structure == DataStructure::TensorTree3 ? 3 : 4; }
    // The block of a direction and spectrum; the last one in the document wins
    // (xml-format.md §7.1). nullptr when absent.
    const DataBlock* find(BlockDirection d, Spectrum s) const;
};

}  // namespace bsdf
