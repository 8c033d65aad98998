#include "wardfleet/controller/checks.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace wardfleet::controller {

void Require(bool ok, std::string_view owner, std::string_view field, double value,
             std::string_view rule) {
  if (ok) return;
  throw std::invalid_argument(std::string(owner) + "." + std::string(field) + " = " +
                              FormatNumber(value) + " is out of range: " + std::string(rule));
}

void RequireIn(std::string_view owner, std::string_view field, double value, double lo, double hi,
               bool lo_open, bool hi_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  if (ok) return;
  Require(false, owner, field, value,
          std::string("expected ") + (lo_open ? "(" : "[") + FormatNumber(lo) + ", " +
              FormatNumber(hi) + (hi_open ? ")" : "]"));
}

void RequireEachIn(std::string_view owner, std::string_view field, std::span<const double> values,
                   double lo, double hi, bool lo_open, bool hi_open) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    RequireIn(owner, std::string(field) + "[" + std::to_string(i) + "]", values[i], lo, hi, lo_open,
              hi_open);
  }
}

void RequirePositive(std::string_view owner, std::string_view field, double value) {
  Require(value > 0.0 && std::isfinite(value), owner, field, value,
          "expected a positive, finite value");
}

void RequireAscendingLengths(std::string_view owner, std::string_view field,
                             std::span<const double> lengths) {
  if (lengths.empty()) {
    throw std::invalid_argument(std::string(owner) + "." + std::string(field) +
                                " is empty: expected one length or more");
  }
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    const std::string name = std::string(field) + "[" + std::to_string(i) + "]";
    RequirePositive(owner, name, lengths[i]);
    if (i > 0) {
      Require(lengths[i] > lengths[i - 1], owner, name, lengths[i],
              "expected more than " + std::string(field) + "[" + std::to_string(i - 1) +
                  "] = " + FormatNumber(lengths[i - 1]));
    }
  }
}

std::string FormatNumber(double value, int significant) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", significant, value);
  return buffer;
}

std::string FormatFixed(double value, int decimals) {
  char buffer[400];  // %f of the largest double needs 309 digits before the point
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string FormatFixedOrDash(double value, int decimals, std::string_view unit) {
  if (!std::isfinite(value)) return "-";
  return FormatFixed(value, decimals) + std::string(unit);
}

}  // namespace wardfleet::controller
