// One whole server cycle with N robots (issue 4): the latest observations into the coordinator
// (BeginCycle: replans, keep-right, right of way), the per-robot APF-MPC solves on the server's
// worker pool across this machine's cores, and EndCycle, as `wardfleet serve` runs it every
// 100 ms. DDS publication is not in it (it is a copy per robot). Between iterations (not timed)
// every robot's plant advances 0.1 s under its command, so the fleet is driving.
//
// The fleet: carts and beds in lanes along the built-in ward's main and side corridors, each sent
// 8 m along its corridor (main corridor east, side corridor west), so that every robot drives
// among neighbours ahead, behind and beside it. Reported per N: cycle median and p99 (ms), the
// cost per robot (the median cycle's wall time over N), and the process's resident
// memory (the map, both planners' roadmaps and the coordinator: what a server holds).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.hpp"
#include "wardfleet/controller/model.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "worker_pool.hpp"

namespace {

using wardfleet::controller::Input;
using wardfleet::controller::State;
using wardfleet::fleet::Coordinator;
using wardfleet::fleet::RobotModel;
using wardfleet::fleet::RobotObservation;

double ResidentMegabytes() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      double kb = 0.0;
      status >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

struct Lane {
  double y, heading;  // the main corridor's lanes head east, the side corridor's west
  bool beds;
};

struct Fleet {
  std::vector<std::string> ids;
  std::vector<RobotModel> models;
  std::vector<State> states;
  std::vector<Input> inputs;
};

// Up to N robots in lanes: beds 3.6 m apart in the main corridor's middle lane, carts 2.0 m apart
// in the others, from x = 11 to 57.
Fleet MakeFleet(int n) {
  const Lane lanes[] = {{17.45, 0.0, true},   {16.55, 0.0, false}, {18.35, 0.0, false},
                        {6.75, M_PI, false},  {7.75, M_PI, false}};
  Fleet f;
  for (int round = 0; static_cast<int>(f.ids.size()) < n && round < 30; ++round) {
    for (const Lane& lane : lanes) {
      const double spacing = lane.beds ? 3.6 : 2.0;
      const double x = lane.heading == 0.0 ? 11.0 + round * spacing : 57.0 - round * spacing;
      if (x < 11.0 || x > 57.0 || static_cast<int>(f.ids.size()) >= n) continue;
      f.ids.push_back("robot_" + std::to_string(f.ids.size() + 1));
      f.models.push_back(lane.beds ? RobotModel::Bed() : RobotModel::Cart());
      State s = State::Zero();
      s << x, lane.y, lane.heading, 0.0, 0.0;
      f.states.push_back(s);
      f.inputs.push_back(Input::Zero());
    }
  }
  return f;
}

const wardfleet::map::WorldMap& World() {
  static const wardfleet::map::WorldMap world(wardfleet::map::DefaultFacility());
  return world;
}

void BM_ServerCycle(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Fleet fleet = MakeFleet(n);
  if (static_cast<int>(fleet.ids.size()) != n) {
    state.SkipWithError("the lanes hold fewer robots than asked for");
    return;
  }
  Coordinator coordinator(World());
  int routed = 0;
  for (int i = 0; i < n; ++i) {
    coordinator.AddRobot(fleet.ids[i], fleet.models[i]);
    const State& s = fleet.states[i];
    const double dx = s[2] == 0.0 ? 8.0 : -8.0;
    const double gx = std::clamp(s[0] + dx, 11.0, 58.0);
    const wardfleet::planner::Route r =
        coordinator.SendTo(fleet.ids[i], {s[0], s[1], s[2]}, {gx, s[1], s[2]});
    routed += r.ok();
    if (!r.ok() && std::getenv("BENCH_VERBOSE")) {
      std::fprintf(stderr, "%s at %.2f %.2f: %s\n", fleet.ids[i].c_str(), s[0], s[1],
                   r.reason.c_str());
    }
  }
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  wardfleet::server::WorkerPool pool(threads);
  std::vector<RobotObservation> observations(n);
  std::vector<double> cycle_ms;
  double t = 0.0;
  double neighbours = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) observations[i] = {fleet.ids[i], fleet.states[i], fleet.inputs[i]};
    const auto start = std::chrono::steady_clock::now();
    coordinator.BeginCycle(wardfleet::fleet::TimeAt(t), observations, {});
    pool.Run(coordinator.num_solves(), [&](std::size_t k) { coordinator.SolveOne(k); });
    const std::vector<wardfleet::fleet::RobotCommand>& commands = coordinator.EndCycle();
    const auto stop = std::chrono::steady_clock::now();
    cycle_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    state.PauseTiming();
    for (const wardfleet::fleet::RobotCommand& c : commands) neighbours += c.neighbours;
    for (int i = 0; i < n; ++i) {
      fleet.inputs[i] = commands[i].input;
      fleet.states[i] = wardfleet::controller::IntegrateRk4(fleet.models[i].geometry,
                                                            fleet.states[i], fleet.inputs[i], 0.1,
                                                            10);
    }
    t += 0.1;
    state.ResumeTiming();
  }
  using wardfleet::bench::Percentile;
  const double median = Percentile(cycle_ms, 0.5);
  state.counters["cycle_ms_median"] = median;
  state.counters["cycle_ms_p99"] = Percentile(cycle_ms, 0.99);
  state.counters["cycle_ms_max"] = Percentile(cycle_ms, 1.0);
  state.counters["ms_per_robot"] = median / n;
  state.counters["routes_ok"] = routed;
  state.counters["neighbours"] = neighbours / (static_cast<double>(n) * cycle_ms.size());
  state.counters["threads"] = threads;
  state.counters["rss_mb"] = ResidentMegabytes();
}
// 300 cycles: 30 s of driving.
BENCHMARK(BM_ServerCycle)->Arg(10)->Arg(50)->Arg(100)->Iterations(300)->Unit(benchmark::kMillisecond);

// A leg's start, on the thread that runs the cycle in `wardfleet serve`: Coordinator::SendTo plans
// the robot's route. With either end leading (CoordinatorSettings::either_end_leads, range 1) it
// plans twice, front and rear first, and keeps the quicker; range 0 is the front always leading
// (serve's default since session 23: docs/fleet.md, "Either end leading"). A bed from each of the
// built-in ward's places to the place 7 further on in the file (40 legs, the roadmap built before
// timing). Reported: the plan's median, p99 and longest wall time (ms), against the 100 ms period.
void BM_LegStart(benchmark::State& state) {
  wardfleet::fleet::CoordinatorSettings settings;
  settings.either_end_leads = state.range(0) != 0;
  Coordinator coordinator(World(), settings);
  const std::vector<wardfleet::map::Place>& places = World().facility().places;
  coordinator.AddRobot("bed", RobotModel::Bed());
  coordinator.SendTo("bed", places[0].pose, places[1].pose);  // builds the roadmap
  std::vector<double> plan_ms;
  int ok = 0;
  std::size_t leg = 0;
  for (auto _ : state) {
    const wardfleet::map::Place& from = places[leg % places.size()];
    const wardfleet::map::Place& to = places[(leg + 7) % places.size()];
    ++leg;
    const auto start = std::chrono::steady_clock::now();
    const wardfleet::planner::Route r = coordinator.SendTo("bed", from.pose, to.pose);
    const auto stop = std::chrono::steady_clock::now();
    plan_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    ok += r.ok();
  }
  using wardfleet::bench::Percentile;
  state.counters["plan_ms_median"] = Percentile(plan_ms, 0.5);
  state.counters["plan_ms_p99"] = Percentile(plan_ms, 0.99);
  state.counters["plan_ms_max"] = Percentile(plan_ms, 1.0);
  state.counters["routes_ok"] = ok;
}
BENCHMARK(BM_LegStart)->Arg(0)->Arg(1)->Iterations(40)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  wardfleet::planner::SeedOmpl(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
