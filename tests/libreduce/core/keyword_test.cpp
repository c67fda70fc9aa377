#include <doctest/doctest.h>

#include <libreduce/core/keyword.h>

using bsdf::keyword_equals;

TEST_CASE("keyword: case-insensitive, never trimmed") {
    CHECK(keyword_equals("LBNL/Shirley-Chiu", "lbnl/shirley-chiu"));
    CHECK(keyword_equals("TensorTree4", "TENSORTREE4"));
    CHECK_FALSE(keyword_equals("Columns ", "Columns"));  // a padded keyword is another keyword
    CHECK_FALSE(keyword_equals(" Visible", "Visible"));
    CHECK_FALSE(keyword_equals("CIE-X", "CIE-Y"));
    CHECK(keyword_equals("", ""));
}
