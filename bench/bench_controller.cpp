// One whole controller step (linearisation, APF, QP build and solve, the candidate remedy) from
// the states of the paper's scenarios A and B, with 0, 5 and 20 obstacles.
//
//   build/bench/bench_controller            BM_ControllerStep/N, N obstacles
//
// Besides Google Benchmark's mean time per step it reports the median and p99 of the individual
// steps (counters median_us, p99_us) since the target is on those: median <= 200 us and
// p99 <= 1 ms with 5 obstacles on this 2-core machine.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <string>
#include <vector>

#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/runs/runner.hpp"
#include "wardfleet/runs/scenario.hpp"

namespace {

using namespace wardfleet;

struct RecordedInput {
  controller::State state;
  controller::Input previous_input;
  std::vector<controller::ReferencePoint> reference;
  std::vector<controller::Obstacle> obstacles;
  std::vector<controller::Segment> walls;
};

// Every controller input of a closed-loop run of the scenario (proposed variant).
std::vector<RecordedInput> Record(const std::string& file) {
  const runs::Scenario sc =
      runs::LoadScenario(std::string(WARDFLEET_SOURCE_DIR) + "/scenarios/" + file);
  std::vector<RecordedInput> out;
  runs::RunOptions options;
  options.on_controller_input = [&out](const controller::MpcInput& in) {
    out.push_back({in.state,
                   in.previous_input,
                   {in.reference.begin(), in.reference.end()},
                   {in.obstacles.begin(), in.obstacles.end()},
                   {in.walls.begin(), in.walls.end()}});
  };
  runs::RunScenario(sc, options);
  return out;
}

// Brings each recorded input to exactly n obstacles: the scenario's own first, then people-sized
// boxes walking along the corridor ahead of the robot (deterministic), so that the extra
// obstacles are within the APF's reach for part of the horizon as they would be in a ward.
std::vector<RecordedInput> WithObstacles(std::vector<RecordedInput> inputs, int n) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> ahead(3.0, 25.0), side(1.6, 2.0), speed(-0.8, 0.8);
  std::vector<std::pair<double, double>> extra;  // (distance ahead, signed lateral offset)
  for (int i = 0; i < 20; ++i) extra.emplace_back(ahead(rng), (i % 2 ? 1.0 : -1.0) * side(rng));
  for (RecordedInput& in : inputs) {
    if (static_cast<int>(in.obstacles.size()) > n) in.obstacles.resize(static_cast<std::size_t>(n));
    int next = 0;
    while (static_cast<int>(in.obstacles.size()) < n) {
      const auto [d, lat] = extra[static_cast<std::size_t>(next++ % extra.size())];
      // Place along the reference: the reference point nearest d metres ahead, offset sideways.
      const auto& ref = in.reference;
      std::size_t j = std::min(ref.size() - 1, static_cast<std::size_t>(d / (5.0 / 3.6 * 0.1)));
      const controller::ReferencePoint& r = ref[j];
      const double h = r.heading;
      const controller::Pose2 pose{r.x - std::sin(h) * lat, r.y + std::cos(h) * lat, h};
      const controller::Vec2 v(std::cos(h) * speed(rng), std::sin(h) * speed(rng));
      in.obstacles.push_back(controller::Obstacle::Box(100 + next, pose, 0.5, 0.5, v));
    }
  }
  return inputs;
}

void BM_ControllerStep(benchmark::State& state) {
  static const std::vector<RecordedInput> a = Record("paper_a_straight_corridor.yaml");
  static const std::vector<RecordedInput> b = Record("paper_b_turning_corridor.yaml");
  std::vector<RecordedInput> all = a;
  all.insert(all.end(), b.begin(), b.end());
  const std::vector<RecordedInput> inputs = WithObstacles(all, static_cast<int>(state.range(0)));
  controller::MpcController mpc({}, {});
  std::vector<double> us;
  us.reserve(1 << 16);
  std::size_t i = 0;
  for (auto _ : state) {
    const RecordedInput& in = inputs[i];
    if (++i == inputs.size()) i = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const controller::MpcResult& r =
        mpc.Step({in.state, in.previous_input, in.reference, in.obstacles, in.walls});
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r.command);
    us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  state.counters["max_us"] = us.back();
  state.counters["states"] = static_cast<double>(inputs.size());
}

BENCHMARK(BM_ControllerStep)->Arg(0)->Arg(5)->Arg(20)->Unit(benchmark::kMicrosecond);

}  // namespace
