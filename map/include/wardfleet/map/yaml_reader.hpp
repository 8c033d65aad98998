#pragma once
// A strict reader for hand-written YAML files (scenarios, facilities): every value is read with
// its line, and every error is a std::invalid_argument "FILE:LINE: what". Unknown and repeated
// keys are errors (with a "did you mean" hint for typos), numbers must be plain finite scalars, and
// a quoted "1.5" is a string, never a number. Nothing here knows a particular format; the formats
// build on it (runs/src/scenario.cpp, map/src/facility.cpp).

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace wardfleet::map::yaml {

using Vec2 = Eigen::Vector2d;

/// "(x, y)", each as messages write numbers (controller::FormatNumber with 10 digits).
std::string FmtPoint(const Vec2& p);
/// Levenshtein distance, for "did you mean" hints.
std::size_t EditDistance(std::string_view a, std::string_view b);

/// A YAML node with what error messages need: its 1-based line and a human-readable label such as
/// "reference.fillet_radius" or "obstacle 'O1': box.length".
struct Item {
  YAML::Node node;
  int line = 0;
  std::string label;
};

/// The node's 1-based line; `fallback` for an empty value ("key:" with nothing after it carries the
/// mark of the following token, which may be lines further down) or a node without a mark.
int LineOf(const YAML::Node& node, int fallback);

class MapReader;

/// The value readers. Every failure goes through Fail(): "FILE:LINE: what".
class Reader {
 public:
  /// `file` names the text in messages; `document` is what the whole text is, for the message
  /// about a top level that is not a mapping ("the scenario", "the facility").
  explicit Reader(std::string file, std::string document = "the document")
      : file_(std::move(file)), document_(std::move(document)) {}

  const std::string& file() const { return file_; }
  const std::string& document() const { return document_; }

  /// Throws std::invalid_argument("FILE:LINE: what"), or "FILE: what" when line <= 0.
  [[noreturn]] void Fail(int line, const std::string& what) const;

  /// "an empty value", "a list of 3 items", "a mapping", "the quoted string \"x\"", "'x'".
  static std::string Describe(const YAML::Node& node);

  /// A plain (unquoted) finite number.
  double Number(const Item& item) const;
  /// A plain integer that fits an int.
  int Integer(const Item& item) const;
  /// true/True/TRUE or false/False/FALSE.
  bool Bool(const Item& item) const;
  /// Any scalar, quoted or not.
  std::string String(const Item& item) const;
  /// The elements of a list, labelled "label[i]".
  std::vector<Item> Elements(const Item& item) const;

  /// A list of exactly N numbers.
  template <int N>
  Eigen::Matrix<double, N, 1> Vector(const Item& item) const {
    const std::vector<Item> elements = Elements(item);
    if (static_cast<int>(elements.size()) != N) {
      Fail(item.line, item.label + ": expected a list of " + std::to_string(N) + " numbers, got " +
                          std::to_string(elements.size()));
    }
    Eigen::Matrix<double, N, 1> v;
    for (int i = 0; i < N; ++i) v[i] = Number(elements[static_cast<std::size_t>(i)]);
    return v;
  }

  /// [x, y].
  Vec2 Point(const Item& item) const;
  /// A list of points: at least `min_points`, no two consecutive ones equal.
  std::vector<Vec2> Polyline(const Item& item, std::size_t min_points) const;

  /// Range checks in the messages' common shape: "<label> must be <rule>, got <value>".
  void Require(bool ok, const Item& item, double value, const std::string& rule) const;
  double Positive(const Item& item) const;     ///< a Number() > 0
  double NonNegative(const Item& item) const;  ///< a Number() >= 0

  /// An optional section given as "key:" with nothing after it reads as absent, so that commenting
  /// out a section's whole contents leaves a valid file.
  std::optional<Item> Section(const MapReader& parent, std::string_view key) const;

 private:
  std::string file_;
  std::string document_;
};

/// The entries of one YAML mapping, checked on construction against the keys the format allows:
/// an unknown or repeated key is an error, never silently ignored.
class MapReader {
 public:
  /// `where` describes the mapping in messages ("at top level", "in reference"); `prefix` is
  /// prepended to each key to form the entries' labels ("" at top level, "reference.").
  MapReader(const Reader& reader, const Item& item, std::string where, std::string prefix,
            std::initializer_list<std::string_view> allowed);
  /// The same with the allowed keys from a table.
  MapReader(const Reader& reader, const Item& item, std::string where, std::string prefix,
            std::span<const std::string_view> allowed);

  std::optional<Item> Get(std::string_view key) const;
  /// Fails with "missing required key 'KEY' WHERE" at the mapping's line.
  Item Require(std::string_view key) const;
  bool Has(std::string_view key) const { return Get(key).has_value(); }
  int line() const { return line_; }
  /// The line of the key itself (not of its value); the mapping's line when absent.
  int KeyLine(std::string_view key) const;

 private:
  struct Entry {
    std::string key;
    int key_line;
    Item value;
  };
  const Reader& reader_;
  std::string where_;
  int line_;
  std::vector<Entry> entries_;
};

/// Parses `text` as exactly one YAML document. Fails with "YAML syntax error: ..." at the error's
/// line, "the file is empty; <a_kind> is a YAML mapping (<doc>)" for an empty text, and
/// "<a_kind> file holds one YAML document, found N" for more than one. `a_kind` is e.g.
/// "a scenario", `doc` the format's documentation ("docs/scenario-format.md").
YAML::Node LoadDocument(const Reader& reader, const std::string& text, std::string_view a_kind,
                        std::string_view doc);

/// The whole file. Throws std::invalid_argument "PATH: cannot open <what>: <reason>" (or "cannot
/// read <what>: it is a directory"); `what` is e.g. "scenario file".
std::string ReadTextFile(const std::string& path, std::string_view what);

}  // namespace wardfleet::map::yaml
