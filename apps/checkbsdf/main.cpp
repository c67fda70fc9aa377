// checkbsdf FILE...: the report a Radiance user knows from checkBSDF: material,
// dimensions, representation, colour, geometry, and per component the
// Lambertian part, the maximum directional-hemispherical value and the minimum
// resolution angle; then checkBSDF's reciprocity errors (reciprocity.h). A file
// with Solar (or NIR) blocks gets that report for every band, after the layer's
// thermal-IR values.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/bsdf/reciprocity.h>
#include <libreduce/xml/xml_reader.h>

namespace {

struct CheckConfig {
    std::vector<std::string> files;
};

std::string type_name(const bsdf::BsdfDocument& doc) {
    using bsdf::DataStructure;
    if (doc.structure == DataStructure::TensorTree3) return "Isotropic_Tensor_Tree";
    if (doc.structure == DataStructure::TensorTree4) return "Anisotropic_Tensor_Tree";
    for (const bsdf::DataBlock& b : doc.blocks) {
        const std::string& n = b.matrix().incident.name();
        if (n == "LBNL/Klems Full") return "Klems_Full";
        if (n == "LBNL/Klems Half") return "Klems_Half";
        if (n == "LBNL/Klems Quarter") return "Klems_Quarter";
        return "Klems_Custom(" + n + ")";
    }
    return "Unknown";
}

std::string dim(const std::optional<double>& v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v ? *v * 100.0 : 0.0);
    return buf;
}

// The bands a file holds blocks of (Visible, Solar, NIR), Visible first, then in
// file order; CIE-Y counts as Visible.
std::vector<bsdf::Spectrum> bands_of(const bsdf::BsdfDocument& doc) {
    using bsdf::Spectrum;
    std::vector<Spectrum> out;
    auto add = [&](Spectrum s) {
        if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
    };
    for (const bsdf::DataBlock& blk : doc.blocks)
        if (blk.spectrum == Spectrum::Visible || blk.spectrum == Spectrum::CieY) add(Spectrum::Visible);
    for (const bsdf::DataBlock& blk : doc.blocks)
        if (blk.spectrum == Spectrum::Solar || blk.spectrum == Spectrum::NIR) add(blk.spectrum);
    return out;
}

// The component table and the reciprocity section of one band.
void report_band(const bsdf::Bsdf& b);

void report(const std::string& path) {
    using namespace bsdf;
    const BsdfDocument doc = read_bsdf_document(path);
    const std::vector<Spectrum> bands = bands_of(doc);
    // One Bsdf per band, all built (so checked) before anything is printed.
    std::vector<Bsdf> per_band;
    for (Spectrum s : bands) per_band.emplace_back(doc, s);
    if (per_band.empty()) per_band.emplace_back(doc);  // reports the library's "no usable block" error
    const Bsdf& b = per_band.front();
    std::printf("=====================================================\n");
    std::printf("Total Reflectance and Transmittance for \"%s\"\n", path.c_str());
    std::printf("Manufacturer: '%s'\n", doc.material.manufacturer.c_str());
    std::printf("BSDF Name: '%s'\n", doc.material.name.c_str());
    std::printf("Dimensions (W x H x Thickness): %s x %s x %s cm\n", dim(doc.material.width).c_str(),
                dim(doc.material.height).c_str(), dim(doc.material.thickness).c_str());
    std::printf("Type: %s\n", type_name(doc).c_str());
    std::printf("Color: %d\n", b.has_colour() ? 1 : 0);
    std::printf("Has Geometry: %d\n", doc.geometry ? 1 : 0);
    // A file of more bands than Visible alone (WINDOW's Solar + Visible files, or
    // genbsdf --band): the bands, the layer's thermal-IR values, then each band.
    const bool multi = !(bands.size() == 1 && bands.front() == Spectrum::Visible);
    if (!multi) {
        report_band(b);
        return;
    }
    std::printf("Bands:");
    for (Spectrum sp : bands) std::printf(" %s", std::string(spectrum_keyword(sp)).c_str());
    std::printf("\n");
    std::string thermal;
    for (const char* key : {"TIR", "EmissivityFront", "EmissivityBack", "ThermalConductivity"})
        for (const auto& [name, value] : doc.material.other)
            if (name == key) thermal += std::string(thermal.empty() ? "" : ", ") + key + " " + value;
    if (!thermal.empty()) std::printf("Thermal IR: %s\n", thermal.c_str());
    for (std::size_t k = 0; k < bands.size(); ++k) {
        std::printf("-- %s --\n", std::string(spectrum_keyword(bands[k])).c_str());
        report_band(per_band[k]);
    }
}

void report_band(const bsdf::Bsdf& b) {
    using namespace bsdf;
    std::printf("%-16s %10s %10s %12s\n", "Component", "Lambertian", "Max. Dir", "Min. Angle");
    struct Row {
        const char* label;
        BlockDirection d;
        double lambertian;
    };
    const Row rows[] = {
        {"Interior Refl", BlockDirection::ReflectionBack, b.lambertian_reflectance(1)},
        {"Exterior Refl", BlockDirection::ReflectionFront, b.lambertian_reflectance(-1)},
        {"Int->Ext Trans", BlockDirection::TransmissionBack, b.lambertian_transmittance(1)},
        {"Ext->Int Trans", BlockDirection::TransmissionFront, b.lambertian_transmittance(-1)},
    };
    for (const Row& r : rows) {
        const BsdfComponent* c = b.component(r.d);
        // checkBSDF's Max. Dir: the largest directional-hemispherical value of the
        // component's data above its Lambertian part (libBSDF's maxHemi), issue 27.
        const double max_dir = c ? c->max_hemi() : 0.0;
        char angle[32] = "-";
        if (c) {
            // Angular diameter of a disk of the smallest projected solid angle.
            std::snprintf(angle, sizeof angle, "%.2f deg", 2 * std::sqrt(c->min_resolution() / kPi) * 180 / kPi);
        }
        std::printf("%-16s %9.1f%% %9.1f%% %12s\n", r.label, 100 * r.lambertian, 100 * max_dir, angle);
    }
    // checkBSDF's reciprocity section, its layout and definition (reciprocity.h),
    // with the number of pairs counted and skipped.
    std::printf("Component\tReciprocity Error (min avg max %%)\n");
    const std::pair<const char*, ReciprocityCheck> checks[] = {
        {"Interior Refl", ReciprocityCheck::InteriorReflection},
        {"Exterior Refl", ReciprocityCheck::ExteriorReflection},
        {"Transmission", ReciprocityCheck::Transmission},
    };
    for (const auto& [label, check] : checks) {
        const ReciprocityStats st = reciprocity(b, check);
        if (!st.checked || st.pairs == 0) {
            std::printf("%s\t0\t0\t0", label);
        } else {
            std::printf("%s\t%5.1f\t%5.1f\t%5.1f", label, 100 * st.min, 100 * st.mean, 100 * st.max);
        }
        if (st.checked) {
            std::printf("\t(%llu pairs; %llu skipped: %s)", (unsigned long long)st.pairs, (unsigned long long)st.skipped,
                        b.is_tree() ? "both values 0" : "a value <= 1e-4");
        }
        std::printf("\n");
    }
}

}  // namespace

int main(int argc, char** argv) {
    CheckConfig config;
    CLI::App app{"checkbsdf: report the contents of BSDF XML files (Klems matrices and tensor trees).\n"
                 "Component names are Radiance's: Interior = front (+Z) side = XML \"Reflection Back\";\n"
                 "Int->Ext Trans = XML \"Transmission Back\"; Ext->Int Trans = XML \"Transmission Front\".\n"
                 "Max. Dir is the largest directional-hemispherical value above the Lambertian part\n"
                 "(as checkBSDF prints it: Lambertian + Max. Dir is the largest total);\n"
                 "Min. Angle the angular diameter of the smallest data cell.\n"
                 "Reciprocity Error: min, average and max over direction pairs of |f(i,o) - f(o,i)| / max,\n"
                 "sampled as Radiance's checkBSDF samples them (Klems: every patch pair with both values\n"
                 "above 1e-4; trees: quadtree sampling down to the data cells), then how many pairs were\n"
                 "counted and skipped (pairs of two zeros, which make checkBSDF's average -nan)."};
    app.add_option("files", config.files, "BSDF XML files")->required();
    CLI11_PARSE(app, argc, argv);
    int status = 0;
    for (const std::string& f : config.files) {
        try {
            report(f);
        } catch (const std::exception& e) {
            std::fflush(stdout);
            std::fprintf(stderr, "checkbsdf: error: %s\n", e.what());
            status = 1;
        }
    }
    return status;
}
