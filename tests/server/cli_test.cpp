// The command line as a user meets it: exit statuses, the JSON summary, error messages for bad
// files, and the QP dump. Runs the built binary (build/wardfleet) as a separate process.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

struct Output {
  int status = -1;
  std::string out;  // standard output
  std::string err;  // standard error
  std::string all() const { return out + err; }
};

Output RunWardfleet(const std::string& args) {
  // ctest runs tests in parallel processes: one standard-error file per process.
  const fs::path err_file =
      fs::temp_directory_path() / ("wardfleet_cli_test_stderr_" + std::to_string(getpid()));
  const std::string cmd = std::string(WARDFLEET_BINARY) + " " + args + " 2>" + err_file.string();
  Output o;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return o;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) o.out += buf.data();
  const int raw = pclose(p);
  o.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  std::ifstream err(err_file);
  o.err.assign(std::istreambuf_iterator<char>(err), std::istreambuf_iterator<char>());
  return o;
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("wardfleet_cli_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Scenario(const std::string& name) {
  return std::string(WARDFLEET_SOURCE_DIR) + "/scenarios/" + name;
}

// A copy of scenario C cut to `seconds` of simulated time.
fs::path ShortScenario(const fs::path& dir, double seconds) {
  std::ifstream in(Scenario("paper_c_comparison.yaml"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "max_time: 40.0";
  text.replace(text.find(key), key.size(), "max_time: " + std::to_string(seconds));
  const fs::path p = dir / "short.yaml";
  std::ofstream(p) << text;
  return p;
}

TEST(Cli, ScenarioRunJsonHasTheInterfaceFields) {
  const fs::path out = TempDir("json");
  const Output o = RunWardfleet("scenario run " + Scenario("paper_a_straight_corridor.yaml") +
                                " --json --out " + out.string());
  ASSERT_EQ(o.status, 0) << o.all();
  const nlohmann::json j = nlohmann::json::parse(o.out);
  for (const char* key :
       {"collision", "collision_time", "min_clearance_obstacles", "min_clearance_walls",
        "lateral_rms", "lateral_max", "max_speed_difference", "limits_held", "reached_end",
        "time_to_end", "step_time_us"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j["step_time_us"].contains("median"));
  EXPECT_TRUE(j["step_time_us"].contains("p99"));
  EXPECT_TRUE(j["step_time_us"].contains("max"));
  EXPECT_EQ(j["collision"], false);
  EXPECT_EQ(j["reached_end"], true);
  EXPECT_TRUE(fs::exists(out / "paper_a_straight_corridor_proposed.csv"));
  EXPECT_TRUE(fs::exists(out / "paper_a_straight_corridor_proposed.png"));
  EXPECT_GT(fs::file_size(out / "paper_a_straight_corridor_proposed.png"), 10000u);
}

TEST(Cli, TheVariantIsChosenOnTheCommandLine) {
  const fs::path dir = TempDir("variant");
  const Output o = RunWardfleet("scenario run " + ShortScenario(dir, 3.0).string() +
                                " --json --variant paper --out " + dir.string());
  ASSERT_EQ(o.status, 0) << o.all();
  EXPECT_EQ(nlohmann::json::parse(o.out)["variant"], "paper");
  const Output bad =
      RunWardfleet("scenario run " + ShortScenario(dir, 3.0).string() + " --variant fast");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("unknown controller variant 'fast'"), std::string::npos) << bad.all();
}

TEST(Cli, AMissingFileIsNamed) {
  const Output o = RunWardfleet("scenario run /nonexistent/dir/x.yaml --json");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("/nonexistent/dir/x.yaml"), std::string::npos) << o.all();
}

TEST(Cli, AMalformedFileGetsFileAndLine) {
  const fs::path dir = TempDir("malformed");
  const fs::path p = dir / "bad.yaml";
  std::ofstream(p) << "name: bad\nreference:\n  polyline: [[0, 0], [10, 0]]\nobstacels: []\n";
  const Output o = RunWardfleet("scenario run " + p.string() + " --json");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find(p.string() + ":4"), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("obstacels"), std::string::npos) << o.all();
}

TEST(Cli, DumpQpWritesEveryQpSelfConsistently) {
  const fs::path dir = TempDir("dump");
  const Output o =
      RunWardfleet("scenario run " + ShortScenario(dir, 1.0).string() + " --json --out " +
                   dir.string() + " --dump-qp " + (dir / "qp").string());
  ASSERT_EQ(o.status, 0) << o.all();
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "qp")) {
    ++files;
    std::ifstream in(entry.path());
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["format"], "wardfleet-qp-dump/1");
    ASSERT_FALSE(j["qps"].empty());
    for (const auto& q : j["qps"]) {
      const int n = q["num_variables"], m = q["num_rows"];
      ASSERT_EQ(q["H"].size(), static_cast<std::size_t>(n));
      ASSERT_EQ(q["A"].size(), static_cast<std::size_t>(m));
      if (q["status"] != "optimal") continue;
      // The objective is 1/2 x'Hx + g'x, and x satisfies the constraints.
      double obj = 0.0;
      for (int i = 0; i < n; ++i) {
        double hx = 0.0;
        for (int k = 0; k < n; ++k) hx += q["H"][i][k].get<double>() * q["x"][k].get<double>();
        obj += q["x"][i].get<double>() * (0.5 * hx + q["g"][i].get<double>());
        EXPECT_GE(q["x"][i].get<double>(), q["lb"][i].get<double>() - 1e-7);
        EXPECT_LE(q["x"][i].get<double>(), q["ub"][i].get<double>() + 1e-7);
      }
      EXPECT_NEAR(obj, q["objective"].get<double>(), 1e-6 * (1 + std::abs(obj)));
      // Infinite bounds are written as null (docs/qp-dump-format.md).
      auto bound = [](const nlohmann::json& v, double missing) {
        return v.is_null() ? missing : v.get<double>();
      };
      const double inf = std::numeric_limits<double>::infinity();
      for (int r = 0; r < m; ++r) {
        double ax = 0.0;
        for (int k = 0; k < n; ++k) ax += q["A"][r][k].get<double>() * q["x"][k].get<double>();
        EXPECT_GE(ax, bound(q["lbA"][r], -inf) - 1e-6);
        EXPECT_LE(ax, bound(q["ubA"][r], inf) + 1e-6);
      }
    }
  }
  EXPECT_EQ(files, 10);  // 1 s at T_s = 0.1 s
}

}  // namespace
