#include <doctest/doctest.h>

#include <libreduce/xml/bsdf_document.h>

using namespace bsdf;

TEST_CASE("bsdf_document: WINDOW names and Radiance sides (xml-format.md 5.1)") {
    CHECK(parse_direction("transmission FRONT") == BlockDirection::TransmissionFront);
    CHECK(!parse_direction("Absorbed Front"));
    CHECK(!parse_direction(" Transmission Front"));
    CHECK(incident_side(BlockDirection::TransmissionFront) == -1);
    CHECK(exiting_side(BlockDirection::TransmissionFront) == 1);
    CHECK(incident_side(BlockDirection::ReflectionBack) == 1);
    CHECK(exiting_side(BlockDirection::ReflectionFront) == -1);
    CHECK(parse_structure("tensortree4") == DataStructure::TensorTree4);
    CHECK(!parse_structure("Diagonal"));
    CHECK(parse_spectrum("cie-u") == Spectrum::CieU);
    CHECK(parse_spectrum("Infrared") == Spectrum::Other);
}

TEST_CASE("bsdf_document: units") {
    CHECK(unit_factor("Meter") == 1.0);
    CHECK(unit_factor("inch") == 0.0254);
    CHECK(unit_factor("FOOT") == 0.3048);
    CHECK(unit_factor("ter") == -1.0);
    CHECK(is_unit("millimeter"));
}

TEST_CASE("bsdf_document: klems_relative_rms is the lambda-weighted relative RMS difference") {
    KlemsMatrix ref;
    ref.incident = ref.exiting = KlemsBasis::of(KlemsKind::Full);
    ref.values.resize(145 * 145);
    for (std::size_t k = 0; k < ref.values.size(); ++k) ref.values[k] = 0.1 + double(k % 37) / 10;
    CHECK(klems_relative_rms(ref, ref) == 0.0);
    KlemsMatrix a = ref;
    for (double& v : a.values) v *= 1.1;  // every bin 10 % high: the RMS is 0.1 whatever the weights
    CHECK(klems_relative_rms(a, ref) == doctest::Approx(0.1).epsilon(1e-12));
    // One bin off: its own weight over the weighted sum of squares.
    KlemsMatrix b = ref;
    b.at(144, 0) += 1;
    const double w = ref.exiting.lambda(144) * ref.incident.lambda(0);
    double den = 0;
    for (int o = 0; o < 145; ++o)
        for (int i = 0; i < 145; ++i) den += ref.exiting.lambda(o) * ref.incident.lambda(i) * ref.at(o, i) * ref.at(o, i);
    CHECK(klems_relative_rms(b, ref) == doctest::Approx(std::sqrt(w / den)).epsilon(1e-12));
    KlemsMatrix zero = ref;
    for (double& v : zero.values) v = 0;
    CHECK(klems_relative_rms(ref, zero) == 0.0);
}
