// The command line as a user meets it: exit statuses, the JSON summary, error messages for bad
// files, and the QP dump; the places, routes and the picture of the ward (docs/cli.md). Runs the
// built binary (build/wardfleet) as a separate process.
//
// Each `route` and `map render --route` builds the planner's roadmap (about 2 s in Release, ten
// times that under ASan): six of them in all here, the other commands are quick.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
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

// --- map places, route, map render --------------------------------------------------------------

constexpr double kPi = std::numbers::pi;

// Poses of facilities/default_ward.yaml (the built-in ward), headings in radians.
struct Expected {
  const char* name;
  double x, y, heading;
};
constexpr Expected kBay03{"bay_03", 21.75, 22.7, kPi / 2};                // heading_deg: 90
constexpr Expected kSoiled01{"soiled_dropoff_01", 36.25, 11.6, kPi / 2};  // heading_deg: 90

void ExpectPose(const nlohmann::json& pose, double x, double y, double heading) {
  ASSERT_EQ(pose.size(), 3u) << pose;
  EXPECT_NEAR(pose[0].get<double>(), x, 1e-9) << pose;
  EXPECT_NEAR(pose[1].get<double>(), y, 1e-9) << pose;
  EXPECT_NEAR(std::remainder(pose[2].get<double>() - heading, 2 * kPi), 0.0, 1e-9) << pose;
}

nlohmann::json ParseJson(const Output& o) {
  try {
    return nlohmann::json::parse(o.out);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "not one JSON object on standard output: " << e.what() << "\n" << o.all();
    return nlohmann::json::object();
  }
}

TEST(CliMap, PlacesJsonListsTheBuiltInWardsPlaces) {
  const Output o = RunWardfleet("map places --json");
  ASSERT_EQ(o.status, 0) << o.all();
  const nlohmann::json j = ParseJson(o);
  ASSERT_TRUE(j.contains("places")) << o.out;
  ASSERT_EQ(j["places"].size(), 33u);  // 20 bays, 2 pickups, 3 dropoffs, 2 lifts, 3 + 3 alcoves
  std::set<std::string> names;
  for (const auto& p : j["places"]) {
    for (const char* key : {"name", "kind", "x", "y", "heading"}) {
      ASSERT_TRUE(p.contains(key)) << key << " in " << p;
    }
    names.insert(p["name"].get<std::string>());
    const std::string name = p["name"];
    if (name == "bay_03") {
      EXPECT_EQ(p["kind"], "bed_bay");
      EXPECT_NEAR(p["x"].get<double>(), kBay03.x, 1e-12);
      EXPECT_NEAR(p["y"].get<double>(), kBay03.y, 1e-12);
      EXPECT_NEAR(p["heading"].get<double>(), kBay03.heading, 1e-12);  // radians, not 90
    }
    if (name == "lift_a") {
      EXPECT_EQ(p["kind"], "elevator_lobby");
    }
    if (name == "charger_02") {
      EXPECT_EQ(p["kind"], "charger");
    }
    if (name == "clean_pickup_01") {
      EXPECT_EQ(p["kind"], "pickup");
    }
    if (name == "bay_17") {
      EXPECT_NEAR(p["heading"].get<double>(), -kPi / 2, 1e-12);  // heading_deg: -90
    }
  }
  EXPECT_EQ(names.size(), 33u) << "repeated names";
  for (const char* name : {"bay_01", "bay_20", "soiled_dropoff_01", "lift_a", "lift_b", "radiology",
                           "parking_03", "charger_01"}) {
    EXPECT_TRUE(names.count(name)) << name;
  }
  // The readable table names them too.
  const Output table = RunWardfleet("map places");
  ASSERT_EQ(table.status, 0) << table.all();
  EXPECT_NE(table.out.find("soiled_dropoff_02"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("elevator_lobby"), std::string::npos) << table.out;
}

TEST(CliRoute, BetweenTwoPlacesIsOkAndRunsFromPoseToPose) {
  const Output o = RunWardfleet("route bay_03 soiled_dropoff_01 --json");
  ASSERT_EQ(o.status, 0) << o.all();
  const nlohmann::json j = ParseJson(o);
  for (const char* key : {"status", "length", "min_clearance", "duration", "plan_time_ms", "path",
                          "from", "to", "robot"}) {
    ASSERT_TRUE(j.contains(key)) << key << " in " << o.out;
  }
  EXPECT_EQ(j["status"], "ok");
  EXPECT_FALSE(j.contains("reason")) << o.out;
  EXPECT_EQ(j["from"], "bay_03");
  EXPECT_EQ(j["to"], "soiled_dropoff_01");
  EXPECT_EQ(j["robot"], "bed");
  const nlohmann::json& path = j["path"];
  ASSERT_GE(path.size(), 2u);
  ExpectPose(path.front(), kBay03.x, kBay03.y, kBay03.heading);
  ExpectPose(path.back(), kSoiled01.x, kSoiled01.y, kSoiled01.heading);
  // Out of room_03 into the main corridor, down the middle cross corridor, along the side
  // corridor, into soiled utility: at least the straight-line distance, the planner's margin
  // kept all along, and slower than 5 km/h on average (doors and the nurse station's slow zone).
  const double straight = std::hypot(kSoiled01.x - kBay03.x, kSoiled01.y - kBay03.y);
  double along = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    along += std::hypot(path[i][0].get<double>() - path[i - 1][0].get<double>(),
                        path[i][1].get<double>() - path[i - 1][1].get<double>());
  }
  EXPECT_NEAR(j["length"].get<double>(), along, 1e-6);
  EXPECT_GT(j["length"].get<double>(), straight);
  EXPECT_GE(j["min_clearance"].get<double>(), 0.15 - 1e-9);  // PlannerSettings::margin
  EXPECT_GT(j["duration"].get<double>(), j["length"].get<double>() / (5.0 / 3.6));
  EXPECT_GE(j["plan_time_ms"].get<double>(), 0.0);
}

TEST(CliRoute, TheSameRouteTwiceIsTheSamePath) {
  const std::string args = "route bay_03 soiled_dropoff_01 --seed 7 --json";
  const Output a = RunWardfleet(args);
  const Output b = RunWardfleet(args);
  ASSERT_EQ(a.status, 0) << a.all();
  ASSERT_EQ(b.status, 0) << b.all();
  const nlohmann::json ja = ParseJson(a), jb = ParseJson(b);
  ASSERT_FALSE(ja["path"].empty());
  EXPECT_EQ(ja["path"], jb["path"]);  // digit for digit, as printed (13 significant digits)
  EXPECT_EQ(ja["length"], jb["length"]);
  EXPECT_EQ(ja["duration"], jb["duration"]);
}

TEST(CliRoute, APoseIsAnEndToo) {
  // In the main corridor facing east, to bay_03.
  const Output o = RunWardfleet("route 30,17.45,0 bay_03 --json");
  ASSERT_EQ(o.status, 0) << o.all();
  const nlohmann::json j = ParseJson(o);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["from"], "30,17.45,0");
  ASSERT_GE(j["path"].size(), 2u);
  ExpectPose(j["path"].front(), 30.0, 17.45, 0.0);
  ExpectPose(j["path"].back(), kBay03.x, kBay03.y, kBay03.heading);
}

TEST(CliRoute, AnUnknownPlaceIsBadInputNamedWithTheClosestNames) {
  const Output o = RunWardfleet("route bay_3 soiled_dropoff_01 --json");
  EXPECT_EQ(o.status, 2) << o.all();
  EXPECT_NE(o.err.find("unknown place 'bay_3'"), std::string::npos) << o.all();
  EXPECT_NE(o.err.find("bay_03"), std::string::npos) << o.all();  // suggested
  EXPECT_TRUE(o.out.empty()) << "no route was planned: " << o.out;
  // Either end; and in the picture's --route as well.
  const Output to = RunWardfleet("route lift_a no_such_place");
  EXPECT_EQ(to.status, 2) << to.all();
  EXPECT_NE(to.err.find("'no_such_place'"), std::string::npos) << to.all();
  const Output render = RunWardfleet("map render --route lift_a bay_99 --out " +
                                     (TempDir("render_unknown") / "w.png").string());
  EXPECT_EQ(render.status, 2) << render.all();
  EXPECT_NE(render.err.find("'bay_99'"), std::string::npos) << render.all();
}

TEST(CliRoute, AMalformedPoseIsBadInput) {
  for (const char* pose : {"12.5,abc,90", "12.5,17.3", "12.5,17.3,90,1", "12.5,,90", "1,2,inf"}) {
    const Output o = RunWardfleet(std::string("route bay_03 ") + pose + " --json");
    EXPECT_EQ(o.status, 2) << pose << ": " << o.all();
    EXPECT_NE(o.err.find(std::string("malformed pose '") + pose + "'"), std::string::npos)
        << o.all();
  }
  const Output robot = RunWardfleet("route bay_03 bay_04 --robot truck");
  EXPECT_EQ(robot.status, 2) << robot.all();
}

TEST(CliRoute, AGoalInsideAWallIsInvalidGoalNotBadInput) {
  // On the centre line of the wall between the main corridor and the north rooms (y = 19.025),
  // west of room_07's door: the bed's footprint lies across the wall.
  const Output o = RunWardfleet("route bay_03 40,19.025,0 --json");
  EXPECT_EQ(o.status, 1) << o.all();
  const nlohmann::json j = ParseJson(o);
  EXPECT_EQ(j["status"], "invalid_goal");
  ASSERT_TRUE(j.contains("reason")) << o.out;
  EXPECT_FALSE(j["reason"].get<std::string>().empty());
  EXPECT_TRUE(j["path"].empty());
  EXPECT_NE(o.err.find("invalid_goal"), std::string::npos) << o.all();
}

// The PNG's signature and its IHDR width.
int PngWidth(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  if (!in || head[1] != 'P' || head[2] != 'N' || head[3] != 'G') return -1;
  return (head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19];
}

TEST(CliMap, RenderWritesThePicture) {
  const fs::path dir = TempDir("render");
  const Output plain = RunWardfleet("map render --out " + (dir / "ward.png").string());
  ASSERT_EQ(plain.status, 0) << plain.all();
  EXPECT_EQ(PngWidth(dir / "ward.png"), 3000);
  EXPECT_GT(fs::file_size(dir / "ward.png"), 100000u);
  // With a route, into a folder that does not exist yet.
  const fs::path routed = dir / "new" / "route.png";
  const Output o = RunWardfleet("map render --route lift_a bay_17 --out " + routed.string());
  ASSERT_EQ(o.status, 0) << o.all();
  EXPECT_EQ(PngWidth(routed), 3000);
  EXPECT_GT(fs::file_size(routed), fs::file_size(dir / "ward.png"));  // the route adds to it
}

TEST(CliMap, RenderToAPathThatCannotBeWrittenIsAnOutputFailure) {
  const fs::path dir = TempDir("render_unwritable");
  std::ofstream(dir / "file") << "a file, not a folder\n";
  const fs::path out = dir / "file" / "ward.png";
  const Output o = RunWardfleet("map render --out " + out.string());
  EXPECT_EQ(o.status, 3) << o.all();
  EXPECT_NE(o.err.find(out.string()), std::string::npos) << o.all();
  EXPECT_FALSE(fs::exists(out));
}

// Issue 15: every error, CLI11's own included, is one line `wardfleet: error: ...`, exit 2.
TEST(Cli, ParseErrorsFollowTheOneErrorFormat) {
  const Output missing = RunWardfleet("route bay_03");
  EXPECT_EQ(missing.status, 2) << missing.all();
  EXPECT_EQ(missing.err.rfind("wardfleet: error: TO is required", 0), 0u) << missing.all();
  EXPECT_NE(missing.err.find("`wardfleet route --help`"), std::string::npos) << missing.all();
  const Output unknown = RunWardfleet("map places --jsn");
  EXPECT_EQ(unknown.status, 2) << unknown.all();
  EXPECT_EQ(unknown.err.rfind("wardfleet: error: ", 0), 0u) << unknown.all();
  const Output version = RunWardfleet("--version");
  EXPECT_EQ(version.status, 0) << version.all();
  EXPECT_EQ(version.out.rfind("wardfleet ", 0), 0u) << version.all();
}

// With no server on the domain, every command that asks one exits 4 (exit_status.hpp).
TEST(Cli, NoServerIsExitFourForEveryCommandThatAsksOne) {
  for (const std::string& command :
       {std::string("status"), std::string("jobs"), std::string("alarms"),
        std::string("dispatch material --from clean_pickup_01 --to soiled_dropoff_01"),
        std::string("cancel job-1"), std::string("pause robot_1")}) {
    const Output o = RunWardfleet(command + " --domain 231 --timeout 1");
    EXPECT_EQ(o.status, 4) << command << ": " << o.all();
    EXPECT_EQ(o.err.rfind("wardfleet: error: ", 0), 0u) << command << ": " << o.all();
  }
}

// `serve --config FILE --check`: the packaged configuration passes; a bad file is FILE:LINE and
// exit 2, an unknown key names the closest one; a flag overrides the file.
TEST(CliServeConfig, CheckPassesOnThePackagedFileAndNamesFileAndLineOtherwise) {
  const fs::path dir = TempDir("serve_config");
  const fs::path good = dir / "serve.yaml";
  {
    std::ifstream in(std::string(WARDFLEET_SOURCE_DIR) + "/packaging/serve.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string yaml = text.str();
    // The packaged store is in /var/lib/wardfleet; here a folder of the test's.
    const std::string key = "store: /var/lib/wardfleet/jobs.sqlite";
    ASSERT_NE(yaml.find(key), std::string::npos);
    yaml.replace(yaml.find(key), key.size(), "store: jobs.sqlite\nhomes:\n  bed_1: parking_01");
    std::ofstream(good) << yaml;
  }
  const Output ok = RunWardfleet("serve --config " + good.string() + " --check");
  EXPECT_EQ(ok.status, 0) << ok.all();
  EXPECT_NE(ok.out.find("serve: ok: domain 0"), std::string::npos) << ok.all();
  EXPECT_NE(ok.out.find((dir / "jobs.sqlite").string()), std::string::npos) << ok.all();
  EXPECT_NE(ok.out.find("1 homes"), std::string::npos) << ok.all();
  const Output flag = RunWardfleet("serve --config " + good.string() + " --domain 17 --check");
  EXPECT_NE(flag.out.find("serve: ok: domain 17"), std::string::npos) << flag.all();

  const auto bad = [&](const std::string& name, const std::string& yaml) {
    const fs::path f = dir / name;
    std::ofstream(f) << yaml;
    const Output o = RunWardfleet("serve --config " + f.string() + " --check");
    EXPECT_EQ(o.status, 2) << name << ": " << o.all();
    return o.err;
  };
  const std::string typo = bad("typo.yaml", "domain: 3\nstroe: x.sqlite\n");
  EXPECT_NE(typo.find("typo.yaml:2: unknown key 'stroe'"), std::string::npos) << typo;
  EXPECT_NE(typo.find("did you mean 'store'"), std::string::npos) << typo;
  const std::string domain = bad("domain.yaml", "log_level: info\ndomain: 300\n");
  EXPECT_NE(domain.find("domain.yaml:2:"), std::string::npos) << domain;
  const std::string place = bad("place.yaml", "homes:\n  bed_1: parking_99\n");
  EXPECT_NE(place.find("unknown place 'parking_99'"), std::string::npos) << place;
  const std::string syntax = bad("syntax.yaml", "domain: [1,\n");
  EXPECT_NE(syntax.find("syntax.yaml:"), std::string::npos) << syntax;
  const Output missing =
      RunWardfleet("serve --config " + (dir / "nope.yaml").string() + " --check");
  EXPECT_EQ(missing.status, 2) << missing.all();
  EXPECT_NE(missing.err.find("nope.yaml: cannot open"), std::string::npos) << missing.all();
}

}  // namespace
