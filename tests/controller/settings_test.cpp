#include "wardfleet/controller/settings.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace wardfleet::controller {
namespace {

std::string ValidationMessage(const MpcSettings& s) {
  try {
    s.Validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MpcSettings, DefaultsAreTableI) {
  const MpcSettings s;
  EXPECT_NO_THROW(s.Validate());
  EXPECT_EQ(s.horizon_steps, 20);
  EXPECT_EQ(s.control_steps, 10);
  EXPECT_DOUBLE_EQ(s.sample_time, 0.1);
  EXPECT_DOUBLE_EQ(s.q_diag[2], 6.0);
  EXPECT_DOUBLE_EQ(s.r_diag[3], 400.0);  // 100 * 4
  EXPECT_DOUBLE_EQ(s.u_max[2], M_PI / 2);
  EXPECT_DOUBLE_EQ(s.du_max[3], M_PI / 12);
  EXPECT_DOUBLE_EQ(s.wheel_speed_max, 1.4);
  EXPECT_DOUBLE_EQ(s.wheel_speed_min, -0.1);
  EXPECT_DOUBLE_EQ(s.a_obs, 3.0);
  EXPECT_DOUBLE_EQ(s.b_obs, 1.8);
  EXPECT_DOUBLE_EQ(s.a_boundary, 0.3);
  EXPECT_DOUBLE_EQ(s.b_boundary, 1.1);
  EXPECT_DOUBLE_EQ(s.speed_difference_bound, 0.1);
}

TEST(MpcSettings, ABadValueIsNamedWithItsValue) {
  MpcSettings s;
  s.horizon_steps = 0;
  EXPECT_EQ(ValidationMessage(s),
            "MpcSettings.horizon_steps = 0 is out of range: expected [1, 100]");
  s = MpcSettings{};
  s.control_steps = 30;
  EXPECT_NE(ValidationMessage(s).find("MpcSettings.control_steps = 30"), std::string::npos);
  s = MpcSettings{};
  s.r_diag[1] = 0.0;
  EXPECT_NE(ValidationMessage(s).find("MpcSettings.r_diag[1] = 0"), std::string::npos);
  s = MpcSettings{};
  s.sample_time = std::nan("");
  EXPECT_NE(ValidationMessage(s).find("MpcSettings.sample_time = nan"), std::string::npos);
  s = MpcSettings{};
  s.u_max[2] = 2.0;  // beyond pi/2
  EXPECT_NE(ValidationMessage(s).find("MpcSettings.u_max[2] = 2"), std::string::npos);
  s = MpcSettings{};
  s.wheel_speed_max = -0.5;
  EXPECT_NE(ValidationMessage(s).find("MpcSettings.wheel_speed_max = -0.5"), std::string::npos);
  VehicleGeometry g;
  g.width = -1.0;
  EXPECT_THROW(g.Validate(), std::invalid_argument);
}

TEST(MpcSettings, VariantNamesRoundTrip) {
  for (Variant v : {Variant::kProposed, Variant::kPlain, Variant::kPaper}) {
    EXPECT_EQ(ParseVariant(ToString(v)), v);
  }
  try {
    ParseVariant("fast");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'fast'"), std::string::npos);
  }
}

}  // namespace
}  // namespace wardfleet::controller
