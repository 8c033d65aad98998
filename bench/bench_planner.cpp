// Route queries on the built-in default ward (map::DefaultFacility()) for the bed, after the
// roadmap is built: the planner a server keeps for the whole day. Times are thread CPU time.
//
//   build/bench/bench_planner
//     BM_RoadmapBuild   building the WorldMap's grid and the bed's roadmap once (what a server pays
//                       at start). Counter: milestones.
//     BM_RouteQuery     one route between two named places, 200 fixed random pairs in turn (seed
//     7),
//                       on a roadmap built beforehand. Counters over the queries: median_ms (target
//                       <= 20), p95_ms (target <= 100), max_ms, ok (routes found), milestones.
//
// docs/planner.md records the figures.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "bench_timing.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"

namespace {

using namespace wardfleet;
using bench::Percentile;
using bench::ThreadCpuMs;

std::vector<std::pair<std::size_t, std::size_t>> Pairs(std::size_t places, int n) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, places - 1);
  std::vector<std::pair<std::size_t, std::size_t>> out;
  while (static_cast<int>(out.size()) < n) {
    const std::size_t a = pick(rng), b = pick(rng);
    if (a != b) out.emplace_back(a, b);
  }
  return out;
}

void BM_RoadmapBuild(benchmark::State& state) {
  const map::Facility& f = map::DefaultFacility();
  std::size_t milestones = 0;
  for (auto _ : state) {
    map::WorldMap world(f);
    planner::RoutePlanner planner(world.grid(), planner::Footprint::Bed(), {},
                                  planner::KeyPoses(f, planner::Footprint::Bed()));
    milestones = planner.RoadmapMilestones();
    benchmark::DoNotOptimize(milestones);
  }
  state.counters["milestones"] = static_cast<double>(milestones);
}
BENCHMARK(BM_RoadmapBuild)->Unit(benchmark::kMillisecond)->Iterations(1)->MeasureProcessCPUTime();

void BM_RouteQuery(benchmark::State& state) {
  const map::Facility& f = map::DefaultFacility();
  map::WorldMap world(f);
  planner::RoutePlanner planner(world.grid(), planner::Footprint::Bed(), {},
                                planner::KeyPoses(f, planner::Footprint::Bed()));
  const auto pairs = Pairs(f.places.size(), 200);
  std::vector<double> ms;
  int ok = 0;
  std::size_t next = 0;
  for (auto _ : state) {
    const auto [a, b] = pairs[next++ % pairs.size()];
    const double start = ThreadCpuMs();
    const planner::Route route = planner.Plan(f.places[a].pose, f.places[b].pose);
    ms.push_back(ThreadCpuMs() - start);
    ok += route.ok() ? 1 : 0;
    benchmark::DoNotOptimize(route.length);
  }
  state.counters["median_ms"] = Percentile(ms, 0.5);
  state.counters["p95_ms"] = Percentile(ms, 0.95);
  state.counters["max_ms"] = Percentile(ms, 1.0);
  state.counters["ok"] = ok;
  state.counters["queries"] = static_cast<double>(ms.size());
  state.counters["milestones"] = static_cast<double>(planner.RoadmapMilestones());
}
BENCHMARK(BM_RouteQuery)->Unit(benchmark::kMillisecond)->Iterations(200)->MeasureProcessCPUTime();

}  // namespace

int main(int argc, char** argv) {
  planner::SeedOmpl(7);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
