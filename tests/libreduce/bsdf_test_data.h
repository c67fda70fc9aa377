// Paths of the BSDF test files: small ones copied into tests/data/bsdf, the rest
// read from the shared data set (tests that need it are skipped when absent).
#pragma once

#include <doctest/doctest.h>

#include <filesystem>
#include <optional>
#include <string>

namespace testdata {

inline std::string local(const std::string& name) { return std::string(FASTBSDF_TEST_DATA) + "/bsdf/" + name; }
inline std::string shared(const std::string& rel) { return std::string(FASTBSDF_SHARED_DATA) + "/" + rel; }
inline bool exists(const std::string& p) { return std::filesystem::exists(p); }

// The path of a shared file, or nothing (with a MESSAGE) when the shared data
// set is absent: the test then skips that file.
inline std::optional<std::string> shared_or_skip(const std::string& rel) {
    const std::string p = shared(rel);
    if (exists(p)) return p;
    MESSAGE("skipped (shared data missing): " << p);
    return std::nullopt;
}

// Every BSDF XML file of the shared data set (xml/ and xml-quirks/).
inline const char* const kSharedXml[] = {
    "xml/frads_blinds30_klems.xml",
    "xml/frads_klems_aniso_high.xml",
    "xml/ignis_blinds_20deg_t45_tt4.xml",
    "xml/ignis_simple_tensor_d2_trans_tt4.xml",
    "xml/ignis_simple_tensor_d3_refl_tt4.xml",
    "xml/ignis_simple_tensor_d3_t3_refl_tt3.xml",
    "xml/ignis_simple_tensor_trans_tt4.xml",
    "xml/pyradiance_clear_window6_klems.xml",
    "xml/pyradiance_metalGrate_klems.xml",
    "xml/pyradiance_t3_tt3.xml",
    "xml/pyradiance_ven45_window6_klems.xml",
    "xml/radiance_sawtooth_klems.xml",
    "xml/radiance_testBSDF_tt3.xml",
    "xml/wincalc_SquareSlat_genBSDF_klems.xml",
    "xml/wincalc_cgdb14060_roller_klems.xml",
    "xml/wincalc_shade_full_fener_klems.xml",
    "xml-quirks/pyradiance_blindsT3_tt3_recoverline.xml",
    "xml-quirks/pyradiance_blinds_klems_recoverline.xml",
    "xml-quirks/radbsdf_test_blinds_kf_recoverline.xml",
};

}  // namespace testdata
