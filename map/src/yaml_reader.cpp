#include "wardfleet/map/yaml_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "wardfleet/controller/checks.hpp"

namespace wardfleet::map::yaml {

std::string FmtPoint(const Vec2& p) {
  return "(" + controller::FormatNumber(p.x(), 10) + ", " + controller::FormatNumber(p.y(), 10) +
         ")";
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

int LineOf(const YAML::Node& node, int fallback) {
  if (!node.IsDefined() || node.IsNull()) return fallback;
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? fallback : mark.line + 1;
}

// --- Reader -------------------------------------------------------------------------------------

void Reader::Fail(int line, const std::string& what) const {
  if (line > 0) throw std::invalid_argument(file_ + ":" + std::to_string(line) + ": " + what);
  throw std::invalid_argument(file_ + ": " + what);
}

std::string Reader::Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "an empty value";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size()) + " items";
  if (node.IsMap()) return "a mapping";
  if (node.Tag() == "!") return "the quoted string \"" + node.Scalar() + "\"";
  return "'" + node.Scalar() + "'";
}

// Plain scalars only: a quoted "1.5" is a string in YAML, and accepting it would make the formats'
// types depend on who reads them.
double Reader::Number(const Item& item) const {
  const YAML::Node& n = item.node;
  if (!n.IsDefined() || !n.IsScalar() || n.Tag() == "!") {
    Fail(item.line, item.label + ": expected a number, got " + Describe(n));
  }
  const std::string& s = n.Scalar();
  static constexpr std::string_view kYamlSpecials[] = {".nan",  ".NaN",  ".NAN",  ".inf",
                                                       ".Inf",  ".INF",  "+.inf", "+.Inf",
                                                       "+.INF", "-.inf", "-.Inf", "-.INF"};
  for (std::string_view special : kYamlSpecials) {
    if (s == special) Fail(item.line, item.label + " must be a finite number, got " + s);
  }
  std::string_view text = s;
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
    Fail(item.line, item.label + ": expected a number, got " + Describe(n));
  }
  if (!std::isfinite(value)) Fail(item.line, item.label + " must be a finite number, got " + s);
  return value;
}

int Reader::Integer(const Item& item) const {
  const YAML::Node& n = item.node;
  if (!n.IsDefined() || !n.IsScalar() || n.Tag() == "!") {
    Fail(item.line, item.label + ": expected an integer, got " + Describe(n));
  }
  std::string_view text = n.Scalar();
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec == std::errc::invalid_argument || end != text.data() + text.size()) {
    Fail(item.line, item.label + ": expected an integer, got " + Describe(n));
  }
  if (ec == std::errc::result_out_of_range || value < std::numeric_limits<int>::min() ||
      value > std::numeric_limits<int>::max()) {
    Fail(item.line, item.label + ": integer " + n.Scalar() + " is too large");
  }
  return static_cast<int>(value);
}

bool Reader::Bool(const Item& item) const {
  const YAML::Node& n = item.node;
  if (n.IsDefined() && n.IsScalar() && n.Tag() != "!") {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  Fail(item.line, item.label + ": expected true or false, got " + Describe(n));
}

std::string Reader::String(const Item& item) const {
  const YAML::Node& n = item.node;
  if (!n.IsDefined() || !n.IsScalar()) {
    Fail(item.line, item.label + ": expected a string, got " + Describe(n));
  }
  return n.Scalar();
}

std::vector<Item> Reader::Elements(const Item& item) const {
  if (!item.node.IsDefined() || !item.node.IsSequence()) {
    Fail(item.line, item.label + ": expected a list, got " + Describe(item.node));
  }
  std::vector<Item> out;
  out.reserve(item.node.size());
  for (std::size_t i = 0; i < item.node.size(); ++i) {
    const YAML::Node element = item.node[i];
    out.push_back(
        {element, LineOf(element, item.line), item.label + "[" + std::to_string(i) + "]"});
  }
  return out;
}

Vec2 Reader::Point(const Item& item) const {
  if (!item.node.IsDefined() || !item.node.IsSequence() || item.node.size() != 2) {
    Fail(item.line, item.label + ": expected a point [x, y], got " + Describe(item.node));
  }
  return Vector<2>(item);
}

// A zero-length piece has no direction, which headings, fillets and the walls' normals need.
std::vector<Vec2> Reader::Polyline(const Item& item, std::size_t min_points) const {
  const std::vector<Item> elements = Elements(item);
  std::vector<Vec2> points;
  points.reserve(elements.size());
  for (const Item& e : elements) points.push_back(Point(e));
  if (points.size() < min_points) {
    Fail(item.line, item.label + " needs at least " + std::to_string(min_points) + " points, got " +
                        std::to_string(points.size()));
  }
  for (std::size_t i = 1; i < points.size(); ++i) {
    if (points[i] == points[i - 1]) {
      Fail(elements[i].line, item.label + ": point " + std::to_string(i) + " " +
                                 FmtPoint(points[i]) + " repeats point " + std::to_string(i - 1) +
                                 "; consecutive points must differ");
    }
  }
  return points;
}

void Reader::Require(bool ok, const Item& item, double value, const std::string& rule) const {
  if (!ok)
    Fail(item.line,
         item.label + " must be " + rule + ", got " + controller::FormatNumber(value, 10));
}

double Reader::Positive(const Item& item) const {
  const double v = Number(item);
  Require(v > 0.0, item, v, "> 0");
  return v;
}

double Reader::NonNegative(const Item& item) const {
  const double v = Number(item);
  Require(v >= 0.0, item, v, ">= 0");
  return v;
}

std::optional<Item> Reader::Section(const MapReader& parent, std::string_view key) const {
  std::optional<Item> item = parent.Get(key);
  if (item && item->node.IsNull()) return std::nullopt;
  return item;
}

// --- MapReader ----------------------------------------------------------------------------------

MapReader::MapReader(const Reader& reader, const Item& item, std::string where, std::string prefix,
                     std::initializer_list<std::string_view> allowed)
    : MapReader(reader, item, std::move(where), std::move(prefix),
                std::span<const std::string_view>(allowed.begin(), allowed.size())) {}

MapReader::MapReader(const Reader& reader, const Item& item, std::string where, std::string prefix,
                     std::span<const std::string_view> allowed)
    : reader_(reader), where_(std::move(where)), line_(item.line) {
  if (!item.node.IsDefined() || !item.node.IsMap()) {
    const std::string what = item.label.empty() ? reader_.document() : item.label;
    reader_.Fail(item.line,
                 what + ": expected a mapping of keys, got " + Reader::Describe(item.node));
  }
  for (auto it = item.node.begin(); it != item.node.end(); ++it) {
    // Copies: the iterator hands out a proxy whose members die with it.
    const YAML::Node key_node = it->first;
    const YAML::Node value_node = it->second;
    const int key_line = LineOf(key_node, line_);
    if (!key_node.IsScalar()) reader_.Fail(key_line, "keys must be plain names " + where_);
    const std::string key = key_node.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string what = "unknown key '" + key + "' " + where_;
      std::string_view best;
      std::size_t best_distance = 3;  // suggest only close matches: typos, not other words
      for (std::string_view candidate : allowed) {
        const std::size_t d = EditDistance(key, candidate);
        if (d < best_distance) {
          best_distance = d;
          best = candidate;
        }
      }
      if (!best.empty()) what += " (did you mean '" + std::string(best) + "'?)";
      what += "; allowed keys:";
      for (std::string_view candidate : allowed) what += " " + std::string(candidate);
      reader_.Fail(key_line, what);
    }
    for (const Entry& e : entries_) {
      if (e.key == key) {
        reader_.Fail(key_line, "duplicate key '" + key + "' " + where_ + " (first given on line " +
                                   std::to_string(e.key_line) + ")");
      }
    }
    entries_.push_back(
        {key, key_line, Item{value_node, LineOf(value_node, key_line), prefix + key}});
  }
}

std::optional<Item> MapReader::Get(std::string_view key) const {
  for (const Entry& e : entries_) {
    if (e.key == key) return e.value;
  }
  return std::nullopt;
}

Item MapReader::Require(std::string_view key) const {
  std::optional<Item> item = Get(key);
  if (!item) reader_.Fail(line_, "missing required key '" + std::string(key) + "' " + where_);
  return *item;
}

int MapReader::KeyLine(std::string_view key) const {
  for (const Entry& e : entries_) {
    if (e.key == key) return e.key_line;
  }
  return line_;
}

// --- Documents and files ------------------------------------------------------------------------

YAML::Node LoadDocument(const Reader& reader, const std::string& text, std::string_view a_kind,
                        std::string_view doc) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    reader.Fail(e.mark.is_null() ? 0 : e.mark.line + 1, "YAML syntax error: " + e.msg);
  }
  if (documents.empty() || (documents.size() == 1 && documents[0].IsNull())) {
    reader.Fail(1, "the file is empty; " + std::string(a_kind) + " is a YAML mapping (" +
                       std::string(doc) + ")");
  }
  if (documents.size() > 1) {
    reader.Fail(LineOf(documents[1], 0), std::string(a_kind) +
                                             " file holds one YAML document, found " +
                                             std::to_string(documents.size()));
  }
  return documents[0];
}

std::string ReadTextFile(const std::string& path, std::string_view what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw std::invalid_argument(path + ": cannot read " + std::string(what) +
                                ": it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::invalid_argument(path + ": cannot open " + std::string(what) + ": " +
                                std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::invalid_argument(path + ": cannot read " + std::string(what));
  return text.str();
}

}  // namespace wardfleet::map::yaml
