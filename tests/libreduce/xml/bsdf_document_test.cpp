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
