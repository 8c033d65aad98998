#include "wardfleet/proto/json_output.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace wardfleet::proto {

namespace {

template <class Json>
void RoundInPlace(Json& j, int digits) {
  if (j.is_number_float()) {
    j = RoundSignificant(j.template get<double>(), digits);
  } else if (j.is_structured()) {
    for (auto& element : j) RoundInPlace(element, digits);
  }
}

}  // namespace

double RoundSignificant(double v, int digits) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  // Through the decimal text rather than by scaling (round(v * 10^k) / 10^k), which is exact only
  // where 10^k is, and overflows for large k; to_chars and from_chars ignore the locale.
  char text[64];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, v, std::chars_format::general,
                                       std::clamp(digits, 1, 17));
  if (ec != std::errc()) return v;
  double out = v;
  std::from_chars(text, end, out);
  return out;
}

nlohmann::json RoundedJson(nlohmann::json j, int digits) {
  RoundInPlace(j, digits);
  return j;
}

nlohmann::ordered_json RoundedJson(nlohmann::ordered_json j, int digits) {
  RoundInPlace(j, digits);
  return j;
}

std::string DumpJson(const nlohmann::json& j, int indent) { return RoundedJson(j).dump(indent); }

std::string DumpJson(const nlohmann::ordered_json& j, int indent) {
  return RoundedJson(j).dump(indent);
}

}  // namespace wardfleet::proto
