// The world map kept current from the built-in default ward's ISNs (map::DefaultFacility(), every
// ISN at its cloud rate: 48 ISNs at 2 Hz as of writing), in steady state: people walking the
// corridors, a few standing, one bed parked in the main corridor. The simulated ISNs
// (sim::IsnSensor, 100 x 100 pixels, 1 cm range noise) send their reduced clouds; only
// WorldMap::Integrate is timed, in thread CPU time.
//
//   build/bench/bench_map            (--benchmark_filter=/10 for the default resolution only)
//     BM_IntegrateCloud/R one ISN cloud as the ISNs send it. Counters: median_ms (target <= 10),
//                         p99_ms, max_ms, points (per cloud), rays_walked (rays that crossed a
//                         voxel still to converge), voxel_updates, memory_MB (target < 100)
//     BM_WardUpkeep/R     every ISN at its cloud rate for one simulated second. Counters:
//                         cpu_ms_per_sim_s (target <= 100, i.e. 10% of one core), max_ms_per_sim_s,
//                         clouds_per_s, points_per_s, memory_MB
//
// R is the octree resolution in cm: 10 (the default, what the targets are for) and 5 (what the
// finer map would cost). Both start after 20 simulated seconds of warm-up (the map converged: every
// voxel the ISNs see clamped, the bed in the map). docs/map.md records the figures.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "bench_timing.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/sim/isn_sensor.hpp"

namespace {

using namespace wardfleet;
using bench::Percentile;
using bench::ThreadCpuMs;

// A person walking to and fro between a and b at `speed`, starting `phase` metres along.
struct Walker {
  controller::Vec2 a, b;
  double speed;
  double phase;

  controller::Pose2 At(double t) const {
    const controller::Vec2 d = b - a;
    const double length = d.norm();
    const double s = std::fmod(phase + speed * t, 2.0 * length);
    const double along = s < length ? s : 2.0 * length - s;
    const controller::Vec2 p = a + d * (along / length);
    const double heading = std::atan2(d.y(), d.x()) + (s < length ? 0.0 : M_PI);
    return {p.x(), p.y(), heading};
  }
};

// The default ward in steady use, and its ISNs' cloud schedule (staggered: ISNs are not
// synchronised).
class Ward {
 public:
  // `resolution`: the octree's (m), which the ISNs reduce to as well.
  explicit Ward(double resolution)
      : facility_(map::DefaultFacility()), map_(facility_, Settings(resolution)) {
    sim::IsnSensorSettings sensor;
    sensor.voxel_size = resolution;
    for (std::size_t i = 0; i < facility_.isns.size(); ++i) {
      sensors_.emplace_back(facility_, facility_.isns[i], sensor, 1000 + i);
      const double period = 1.0 / facility_.isns[i].cloud_rate;
      next_.push_back(period * static_cast<double>(i) / static_cast<double>(facility_.isns.size()));
    }
    // Main corridor (y 15.95..18.95), side corridor (y 6.05..8.45), the two cross corridors and
    // the lift lobby.
    walkers_ = {
        {{9.6, 16.5}, {59.3, 16.5}, 1.2, 3.0},  {{9.6, 17.4}, {59.3, 17.4}, 1.0, 20.0},
        {{9.6, 18.4}, {59.3, 18.4}, 1.4, 41.0}, {{9.6, 17.0}, {59.3, 17.0}, 0.8, 60.0},
        {{9.6, 17.9}, {59.3, 17.9}, 1.1, 77.0}, {{9.6, 16.6}, {59.3, 16.6}, 0.9, 90.0},
        {{9.6, 6.7}, {59.3, 6.7}, 1.2, 10.0},   {{9.6, 7.8}, {59.3, 7.8}, 1.0, 55.0},
        {{9.6, 7.2}, {59.3, 7.2}, 1.3, 80.0},   {{33.0, 6.6}, {33.0, 18.4}, 1.0, 4.0},
        {{58.5, 6.6}, {58.5, 18.4}, 1.1, 9.0},  {{3.8, 9.0}, {8.5, 16.0}, 0.7, 2.0},
    };
    standing_ = {sim::BoxObject::Person({26.0, 16.4, 0.0}),   // at the nurse station
                 sim::BoxObject::Person({5.5, 12.5, 1.0}),    // in the lift lobby
                 sim::BoxObject::Person({47.0, 8.0, -2.0})};  // by a room door
    bed_ = sim::BoxObject::Bed({40.0, 16.55, 0.0});  // parked along the main corridor's south wall
    while (time_ < 20.0) Next(nullptr);              // warm-up
  }

  const map::WorldMap& map() const { return map_; }
  double time() const { return time_; }

  // The next cloud of any ISN, integrated. Returns the CPU time (ms) of Integrate alone; only
  // that is timed when `state` is given.
  double Next(benchmark::State* state, map::IntegrationStats* stats = nullptr) {
    const std::size_t i =
        static_cast<std::size_t>(std::min_element(next_.begin(), next_.end()) - next_.begin());
    time_ = next_[i];
    next_[i] += 1.0 / facility_.isns[i].cloud_rate;
    std::vector<sim::BoxObject> scene = standing_;
    scene.push_back(bed_);
    for (const Walker& w : walkers_) scene.push_back(sim::BoxObject::Person(w.At(time_)));
    const map::PointCloud cloud = sensors_[i].Capture(time_, scene);
    if (state != nullptr) state->ResumeTiming();
    const double start = ThreadCpuMs();
    const map::IntegrationStats s = map_.Integrate(cloud);
    const double ms = ThreadCpuMs() - start;
    if (state != nullptr) state->PauseTiming();
    if (stats != nullptr) *stats = s;
    return ms;
  }
  double NextCloudTime() const { return *std::min_element(next_.begin(), next_.end()); }

 private:
  static map::MapSettings Settings(double resolution) {
    map::MapSettings s;
    s.octree_resolution = resolution;
    return s;
  }

  const map::Facility& facility_;
  map::WorldMap map_;
  std::vector<sim::IsnSensor> sensors_;
  std::vector<double> next_;  // s, each ISN's next cloud
  std::vector<Walker> walkers_;
  std::vector<sim::BoxObject> standing_;
  sim::BoxObject bed_;
  double time_ = 0.0;
};

// Argument: the octree resolution in cm (10: the default; 5: what the finer map would cost).
void BM_IntegrateCloud(benchmark::State& state) {
  Ward ward(0.01 * static_cast<double>(state.range(0)));
  std::vector<double> ms;
  double points = 0.0, rays = 0.0, updates = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    map::IntegrationStats stats;
    ms.push_back(ward.Next(&state, &stats));
    points += static_cast<double>(stats.points_in);
    rays += static_cast<double>(stats.rays_cast);
    updates += static_cast<double>(stats.voxels_updated);
    state.ResumeTiming();
  }
  const double n = static_cast<double>(ms.size());
  state.counters["median_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  state.counters["max_ms"] = Percentile(ms, 1.0);
  state.counters["points"] = points / n;
  state.counters["rays_walked"] = rays / n;
  state.counters["voxel_updates"] = updates / n;
  state.counters["memory_MB"] = static_cast<double>(ward.map().MemoryBytes()) / 1e6;
  state.counters["leaves"] = static_cast<double>(ward.map().OctreeLeafCount());
}
// 900 clouds: 10 simulated seconds of the whole ward.
BENCHMARK(BM_IntegrateCloud)->Arg(10)->Arg(5)->Iterations(900)->Unit(benchmark::kMillisecond);

void BM_WardUpkeep(benchmark::State& state) {
  Ward ward(0.01 * static_cast<double>(state.range(0)));
  std::vector<double> per_second;
  double clouds = 0.0, points = 0.0;
  double end = std::floor(ward.NextCloudTime());  // each iteration: [end, end + 1)
  for (auto _ : state) {
    state.PauseTiming();
    end += 1.0;
    double ms = 0.0;
    while (ward.NextCloudTime() < end) {
      map::IntegrationStats stats;
      ms += ward.Next(&state, &stats);
      clouds += 1.0;
      points += static_cast<double>(stats.points_in);
    }
    per_second.push_back(ms);
    state.ResumeTiming();
  }
  const double n = static_cast<double>(per_second.size());
  state.counters["cpu_ms_per_sim_s"] =
      std::accumulate(per_second.begin(), per_second.end(), 0.0) / n;
  state.counters["max_ms_per_sim_s"] = Percentile(per_second, 1.0);
  state.counters["clouds_per_s"] = clouds / n;
  state.counters["points_per_s"] = points / n;
  state.counters["memory_MB"] = static_cast<double>(ward.map().MemoryBytes()) / 1e6;
}
// 20 simulated seconds.
BENCHMARK(BM_WardUpkeep)->Arg(10)->Arg(5)->Iterations(20)->Unit(benchmark::kMillisecond);

}  // namespace
