#pragma once
// The JSON the command line prints and writes (the --json outputs, the summary files, the logs):
// floating-point numbers rounded to a readable precision in one place, at the output edge.
//
// nlohmann::json prints a double with the shortest text that reads back as the same double, which
// for a computed value shows its binary noise: 0.571 computed as 571 * 0.001 prints
// 0.5710000000000001. The noise sits in the 16th and 17th significant digits (a little higher
// after long sums); rounded to 13 significant digits the value prints 0.571. 13 rather than
// fewer: the outputs' consumers compare headings in radians with pi / 2 to 1e-12 (map places,
// route: tests/cli/cli_test.cpp), and 12 digits leave pi / 2 4.9e-12 off. The QP dump
// (docs/qp-dump-format.md) is the exception: it keeps every bit, so that a QP solved again from
// it is the same QP.

#include <nlohmann/json.hpp>
#include <string>

namespace wardfleet::proto {

/// Significant digits the command line's JSON keeps of a floating-point number.
inline constexpr int kJsonSignificantDigits = 13;

/// v rounded to `digits` (1 to 17) significant digits: the double nearest to its `digits`-digit
/// decimal, so that it prints as that decimal. Zero and non-finite values are returned as they
/// are.
double RoundSignificant(double v, int digits = kJsonSignificantDigits);

/// j with every floating-point number in it (at any depth) rounded with RoundSignificant. Integers
/// (signed and unsigned), strings, booleans and null are unchanged.
nlohmann::json RoundedJson(nlohmann::json j, int digits = kJsonSignificantDigits);
nlohmann::ordered_json RoundedJson(nlohmann::ordered_json j, int digits = kJsonSignificantDigits);

/// RoundedJson(j).dump(indent): the text of every JSON output of the command line. indent < 0:
/// one line.
std::string DumpJson(const nlohmann::json& j, int indent = -1);
std::string DumpJson(const nlohmann::ordered_json& j, int indent = -1);

}  // namespace wardfleet::proto
