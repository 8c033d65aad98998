#include "serve_config.hpp"

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "wardfleet/map/yaml_reader.hpp"

namespace wardfleet::cli {

namespace {

namespace fs = std::filesystem;
using map::yaml::Item;
using map::yaml::Reader;

// One serve setting: its key in the file, its flag, how the file sets it and how a flag's value
// is taken over. One table, so that the file and the command line cannot drift apart.
struct Setting {
  std::string_view key;
  std::string_view flag;
  std::function<void(const Reader&, const Item&, const fs::path& dir, ServeOptions&)> read;
  std::function<void(const ServeOptions& from, ServeOptions& to)> take;
};

std::string PathFrom(const fs::path& dir, const std::string& value) {
  const fs::path p(value);
  return p.is_absolute() ? value : (dir / p).lexically_normal().string();
}

// A mapping ROBOT: PLACE, as the ROBOT=PLACE strings of --goal and --home.
std::vector<std::string> Assignments(const Reader& r, const Item& item) {
  if (!item.node.IsMap()) {
    r.Fail(item.line,
           item.label + ": expected a mapping ROBOT: PLACE, got " + Reader::Describe(item.node));
  }
  std::vector<std::string> out;
  for (const auto& kv : item.node) {
    const Item key{kv.first, map::yaml::LineOf(kv.first, item.line), item.label};
    const Item value{kv.second, map::yaml::LineOf(kv.second, key.line),
                     item.label + "." + kv.first.Scalar()};
    out.push_back(r.String(key) + "=" + r.String(value));
  }
  return out;
}

// How a flag's value is taken over the file's: the one member it sets.
template <auto Member>
void Take(const ServeOptions& from, ServeOptions& to) {
  to.*Member = from.*Member;
}

const std::vector<Setting>& Settings() {
  static const std::vector<Setting> settings = {
      {"domain", "--domain",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         const int d = r.Integer(i);
         r.Require(d >= 0 && d <= 232, i, d, "a DDS domain id in [0, 232]");
         o.domain = static_cast<std::uint32_t>(d);
       },
       &Take<&ServeOptions::domain>},
      {"facility", "--facility",
       [](const Reader& r, const Item& i, const fs::path& dir, ServeOptions& o) {
         o.facility_file = PathFrom(dir, r.String(i));
       },
       &Take<&ServeOptions::facility_file>},
      {"store", "--store",
       [](const Reader& r, const Item& i, const fs::path& dir, ServeOptions& o) {
         o.store = PathFrom(dir, r.String(i));
       },
       &Take<&ServeOptions::store>},
      {"threads", "--threads",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.threads = r.Integer(i);
         r.Require(o.threads >= 0, i, o.threads, ">= 0 (0: one per core)");
       },
       &Take<&ServeOptions::threads>},
      {"log_level", "--log-level",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.log_level = r.String(i);
       },
       &Take<&ServeOptions::log_level>},
      {"seed", "--seed",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         const int s = r.Integer(i);
         r.Require(s >= 0, i, s, ">= 0");
         o.seed = static_cast<std::uint32_t>(s);
       },
       &Take<&ServeOptions::seed>},
      {"duration", "--duration",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.duration = r.NonNegative(i);
       },
       &Take<&ServeOptions::duration>},
      {"stats", "--stats",
       [](const Reader& r, const Item& i, const fs::path& dir, ServeOptions& o) {
         o.stats_file = PathFrom(dir, r.String(i));
       },
       &Take<&ServeOptions::stats_file>},
      {"blind_speed", "--blind-speed",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.blind_speed = r.Positive(i);
       },
       &Take<&ServeOptions::blind_speed>},
      {"cloud_budget_ms", "--cloud-budget-ms",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.cloud_budget_ms = r.NonNegative(i);
       },
       &Take<&ServeOptions::cloud_budget_ms>},
      {"auto_confirm", "--auto-confirm",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.auto_confirm = r.NonNegative(i);
       },
       &Take<&ServeOptions::auto_confirm>},
      {"recover_wait", "--recover-wait",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.recover_wait = r.NonNegative(i);
       },
       &Take<&ServeOptions::recover_wait>},
      {"homes", "--home",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.homes = Assignments(r, i);
       },
       &Take<&ServeOptions::homes>},
      {"goals", "--goal",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.goals = Assignments(r, i);
       },
       &Take<&ServeOptions::goals>},
      {"tour", "--tour",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) { o.tour = r.Bool(i); },
       &Take<&ServeOptions::tour>},
      {"either_end_leads", "--either-end-leads",
       [](const Reader& r, const Item& i, const fs::path&, ServeOptions& o) {
         o.either_end_leads = r.Bool(i);
       },
       &Take<&ServeOptions::either_end_leads>},
  };
  return settings;
}

}  // namespace

ServeOptions LoadServeConfig(const std::string& path) {
  const Reader reader(path, "the configuration");
  const std::string text = map::yaml::ReadTextFile(path, "configuration file");
  const YAML::Node root =
      map::yaml::LoadDocument(reader, text, "a serve configuration", "docs/cli.md");
  const Item top{root, map::yaml::LineOf(root, 1), ""};
  std::vector<std::string_view> allowed;
  for (const Setting& s : Settings()) allowed.push_back(s.key);
  const map::yaml::MapReader keys(reader, top, "at top level", "", allowed);
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  ServeOptions options;
  for (const Setting& s : Settings()) {
    if (const std::optional<Item> item = keys.Get(s.key)) s.read(reader, *item, dir, options);
  }
  return options;
}

ServeOptions OverrideWithFlags(ServeOptions options, const ServeOptions& flags,
                               const CLI::App& serve) {
  for (const Setting& s : Settings()) {
    if (serve.count(std::string(s.flag)) > 0) s.take(flags, options);
  }
  return options;
}

}  // namespace wardfleet::cli
