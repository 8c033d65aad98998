#include "wardfleet/controller/settings.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::controller {

const char* ToString(Variant variant) {
  switch (variant) {
    case Variant::kProposed:
      return "proposed";
    case Variant::kPlain:
      return "plain";
    case Variant::kPaper:
      return "paper";
  }
  return "unknown";
}

Variant ParseVariant(std::string_view text) {
  if (text == "proposed") return Variant::kProposed;
  if (text == "plain") return Variant::kPlain;
  if (text == "paper") return Variant::kPaper;
  throw std::invalid_argument("unknown controller variant '" + std::string(text) +
                              "' (expected proposed, plain or paper)");
}

void VehicleGeometry::Validate() const {
  constexpr const char* kOwner = "VehicleGeometry";
  RequireIn(kOwner, "l_f", l_f, 0.0, 10.0, true, false);
  RequireIn(kOwner, "l_r", l_r, 0.0, 10.0, true, false);
  RequireIn(kOwner, "length", length, 0.0, 20.0, true, false);
  RequireIn(kOwner, "width", width, 0.0, 10.0, true, false);
}

void MpcSettings::Validate() const {
  constexpr const char* kOwner = "MpcSettings";
  RequireIn(kOwner, "horizon_steps", horizon_steps, 1, 100, false, false);
  RequireIn(kOwner, "control_steps", control_steps, 1, horizon_steps, false, false);
  RequireIn(kOwner, "sample_time", sample_time, 0.0, 1.0, true, false);
  RequireEachIn(kOwner, "q_diag",
                std::span<const double>(q_diag.data(), static_cast<std::size_t>(q_diag.size())),
                0.0, 1e9, false);
  RequireEachIn(kOwner, "r_diag",
                std::span<const double>(r_diag.data(), static_cast<std::size_t>(r_diag.size())),
                0.0, 1e9, true);
  constexpr double kHalfPi = 1.5707963267948966;
  for (int i = 0; i < kNumInputs; ++i) {
    const double limit = i < 2 ? 10.0 : kHalfPi + 1e-12;
    const std::string max_name = "u_max[" + std::to_string(i) + "]";
    const std::string min_name = "u_min[" + std::to_string(i) + "]";
    RequireIn(kOwner, max_name.c_str(), u_max[i], i < 2 ? 0.0 : -limit, limit, i < 2, false);
    RequireIn(kOwner, min_name.c_str(), u_min[i], -limit, u_max[i], false, true);
    const std::string dmax = "du_max[" + std::to_string(i) + "]";
    const std::string dmin = "du_min[" + std::to_string(i) + "]";
    RequireIn(kOwner, dmax.c_str(), du_max[i], 0.0, 1e3, true, false);
    RequireIn(kOwner, dmin.c_str(), du_min[i], -1e3, 0.0, false, true);
  }
  RequireIn(kOwner, "wheel_speed_min", wheel_speed_min, -10.0, 0.0, false, false);
  RequireIn(kOwner, "wheel_speed_max", wheel_speed_max, wheel_speed_min, 10.0, true, false);
  RequireIn(kOwner, "speed_difference_bound", speed_difference_bound, 0.0, 1.0, false, false);
  RequireIn(kOwner, "a_obs", a_obs, 0.0, 1e6, false, false);
  RequireIn(kOwner, "b_obs", b_obs, 0.0, 5.0, true, false);
  RequireIn(kOwner, "a_boundary", a_boundary, 0.0, 1e6, false, false);
  RequireIn(kOwner, "b_boundary", b_boundary, 0.0, 5.0, true, false);
  RequireIn(kOwner, "apf_cutoff_distance", apf_cutoff_distance, 0.0, 100.0, true, false);
  RequireIn(kOwner, "apf_min_distance", apf_min_distance, 0.0, 1.0, true, false);
  RequireIn(kOwner, "wall_margin", wall_margin, 0.0, 1.0, false, false);
  RequireIn(kOwner, "obstacle_margin", obstacle_margin, 0.0, 1.0, false, false);
  RequireIn(kOwner, "max_heading_error", max_heading_error, 0.0, M_PI, false, false);
  RequireIn(kOwner, "wall_apf_along_path", wall_apf_along_path, 0.0, 1.0, false, false);
  RequireIn(kOwner, "wall_apf_reference_clearance", wall_apf_reference_clearance, 0.0, 5.0, false,
            false);
  RequireIn(kOwner, "reference_seed_speed", reference_seed_speed, 0.0, 1.0, false, false);
  RequireIn(kOwner, "standstill_align_error", standstill_align_error, 0.0, M_PI, false, false);
  RequireIn(kOwner, "separation_range", separation_range, 0.0, 10.0, true, false);
  RequireIn(kOwner, "lookahead_steps", lookahead_steps, 0, 200, false, false);
  RequireIn(kOwner, "blocking_clearance", blocking_clearance, 0.0, 5.0, false, false);
  RequireIn(kOwner, "pass_clearance", pass_clearance, 0.0, 5.0, false, false);
  RequireIn(kOwner, "min_gap_clearance", min_gap_clearance, 0.0, pass_clearance, false, false);
  RequireIn(kOwner, "shift_ramp_length", shift_ramp_length, 0.0, 50.0, true, false);
  RequireIn(kOwner, "candidate_hysteresis", candidate_hysteresis, 0.0, 1.0, false, true);
  RequireIn(kOwner, "collision_penalty", collision_penalty, 0.0, 1e12, true, false);
  Require(variant == Variant::kProposed || variant == Variant::kPlain || variant == Variant::kPaper,
          kOwner, "variant", static_cast<double>(variant), "unknown variant");
}

}  // namespace wardfleet::controller
