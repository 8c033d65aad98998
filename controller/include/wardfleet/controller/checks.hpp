#pragma once
// The one settings check and the one number formatter of the code base (issue 16: each was
// written in up to eleven files). controller/ is the module every other one may use.
//
// A settings struct's Validate() calls these with its own name as `owner`; the message then names
// the struct, the field, the value and the rule, e.g.
//   MpcSettings.horizon_steps = 0 is out of range: expected [1, 100]
#include <span>
#include <string>
#include <string_view>

namespace wardfleet::controller {

/// Throws std::invalid_argument "<owner>.<field> = <value> is out of range: <rule>" unless `ok`.
void Require(bool ok, std::string_view owner, std::string_view field, double value,
             std::string_view rule);

/// `value` finite and within [lo, hi] (an end open when asked): else the message of Require with
/// the rule "expected [lo, hi]" ("(" and ")" for open ends).
void RequireIn(std::string_view owner, std::string_view field, double value, double lo, double hi,
               bool lo_open = false, bool hi_open = false);

/// RequireIn for each of `values`, named "<field>[i]".
void RequireEachIn(std::string_view owner, std::string_view field, std::span<const double> values,
                   double lo, double hi, bool lo_open = false, bool hi_open = false);

/// `value` finite and > 0: else the rule "expected a positive, finite value".
void RequirePositive(std::string_view owner, std::string_view field, double value);

/// Lengths to try in turn: not empty, each positive and finite, ascending. The message names the
/// element ("<field>[i]") that breaks it, or says the list is empty.
void RequireAscendingLengths(std::string_view owner, std::string_view field,
                             std::span<const double> lengths);

/// A number as `std::ostream` writes it by default (6 significant digits, "%g"): 0.3, 1e-05, inf;
/// with `significant`, that many digits.
std::string FormatNumber(double value, int significant = 6);

/// A number with `decimals` digits after the point ("%.*f"): 12.0, 0.35.
std::string FormatFixed(double value, int decimals);
/// FormatFixed with `unit` appended ("0.35 m"), or "-" when the value is not finite (a clearance
/// with nothing to measure).
std::string FormatFixedOrDash(double value, int decimals, std::string_view unit = "");

}  // namespace wardfleet::controller
