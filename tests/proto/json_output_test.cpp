// The command line's JSON text (proto/json_output.hpp): floats rounded to 13 significant digits,
// everything else as it was.

#include "wardfleet/proto/json_output.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

namespace wardfleet::proto {
namespace {

// Issue 15: WardSimJson's round(u / 0.001) * 0.001 printed as 0.5710000000000001.
TEST(JsonOutput, AComputedValuePrintsAsItsShortDecimal) {
  const double u = std::round(0.5712 / 0.001) * 0.001;
  ASSERT_EQ(nlohmann::json(u).dump(), "0.5710000000000001");  // what nlohmann prints by itself
  EXPECT_EQ(DumpJson(nlohmann::json(u)), "0.571");
  EXPECT_EQ(DumpJson(nlohmann::json(0.1 + 0.2)), "0.3");
  EXPECT_EQ(DumpJson(nlohmann::json(656.4680000000046)), "656.468");  // a p99 of step times
  EXPECT_EQ(DumpJson(nlohmann::json(2.0 / 3.0)), "0.6666666666667");
  EXPECT_EQ(DumpJson(nlohmann::json(-1234.567890123456)), "-1234.567890123");
  EXPECT_EQ(DumpJson(nlohmann::json(6.02214076e23 * (1.0 + 1e-14))), "6.02214076e+23");
  EXPECT_EQ(DumpJson(nlohmann::json(1.0 / 3.0 * 1e-300)), "3.333333333333e-301");
}

TEST(JsonOutput, ExactValuesAndOtherTypesAreUnchanged) {
  const nlohmann::json j = {{"int", 123456789012345},
                            {"unsigned", std::uint64_t{18446744073709551615u}},
                            {"negative", -42},
                            {"whole", 7200.0},
                            {"short", 0.25},
                            {"zero", 0.0},
                            {"text", "0.5710000000000001"},
                            {"flag", true},
                            {"nothing", nullptr}};
  const nlohmann::json r = RoundedJson(j);
  EXPECT_EQ(r, j);
  EXPECT_TRUE(r["int"].is_number_integer());
  EXPECT_TRUE(r["unsigned"].is_number_unsigned());
  EXPECT_TRUE(r["whole"].is_number_float());
  EXPECT_EQ(DumpJson(nlohmann::json(7200.0)), "7200.0");  // still a float, as nlohmann writes it
  // Non-finite values stay what they are (nlohmann writes them as null).
  EXPECT_TRUE(std::isnan(RoundedJson(nlohmann::json(std::nan(""))).get<double>()));
  EXPECT_EQ(DumpJson(nlohmann::json(std::numeric_limits<double>::infinity())), "null");
}

TEST(JsonOutput, EveryFloatAtAnyDepthIsRoundedAndTheOrderKept) {
  nlohmann::ordered_json j;
  j["z"] = 0.1 * 3;
  j["a"] = {{"deep", {1.0 / 3.0, {{"deeper", 0.7 * 3}}}}};
  j["m"] = nlohmann::ordered_json::array({1, 0.1 * 3, "x"});
  EXPECT_EQ(DumpJson(j),
            R"({"z":0.3,"a":{"deep":[0.3333333333333,{"deeper":2.1}]},"m":[1,0.3,"x"]})");
  EXPECT_EQ(DumpJson(j, 2).find('\n') != std::string::npos, true);  // indent is passed on
}

TEST(JsonOutput, RoundSignificantKeepsTheGivenDigits) {
  EXPECT_EQ(RoundSignificant(3.14159265358979, 3), 3.14);
  EXPECT_EQ(RoundSignificant(-0.000123456, 2), -0.00012);
  EXPECT_EQ(RoundSignificant(987654321987.0, 9), 987654322000.0);
  EXPECT_EQ(RoundSignificant(0.0), 0.0);
  // Within half a unit of the 13th digit: 0.5e-12 of the leading digit's unit, so at most 5e-13
  // of the value; headings in radians keep 1e-12 (what map places' and route's readers expect).
  for (double v : {17.450000000000003, 1e-9 / 7.0, 12345.6789012, 0.30000000000000004,
                   std::numbers::pi / 2, -std::numbers::pi}) {
    EXPECT_NEAR(RoundSignificant(v), v, 5e-13 * std::abs(v)) << v;
  }
}

}  // namespace
}  // namespace wardfleet::proto
