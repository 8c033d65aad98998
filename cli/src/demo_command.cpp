// `wardfleet demo`: `serve` and `sim` as two child processes of this one (fork and exec of
// /proc/self/exe) on a DDS domain of their own over loopback, for a given time in real time; then
// a summary from the simulator's ground truth (sim/truth.hpp) and the server's stats file, and a
// replay page (docs/server.md, "Demo").

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "demo_jobs.hpp"
#include "fleet_commands.hpp"
#include "map_commands.hpp"
#include "wardfleet/cli/child_process.hpp"
#include "wardfleet/cli/demo_facility.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/server/run_stats.hpp"
#include "wardfleet/sim/truth.hpp"

namespace wardfleet::cli {

using server::Percentiles;
using server::Summarise;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The replay: one self-contained HTML page (canvas + JS), the facility's solid pieces, places and
// ISN coverage, and the robots' and people's true tracks at 5 Hz.
void WriteReplay(const fs::path& path, const map::Facility& facility,
                 const std::vector<sim::TruthSample>& samples, const json& summary) {
  json walls = json::array();
  for (const auto& piece : facility.SolidPieces()) {
    json poly = json::array();
    for (int i = 0; i < piece.size(); ++i)
      poly.push_back({piece.vertex(i).x(), piece.vertex(i).y()});
    walls.push_back(poly);
  }
  json outline = json::array();
  for (const auto& p : facility.outline) outline.push_back({p.x(), p.y()});
  json places = json::array();
  for (const auto& p : facility.places) places.push_back({p.name, p.pose.x, p.pose.y});
  json frames = json::array();
  double next_t = -1e9;
  for (const sim::TruthSample& s : samples) {
    if (s.t < next_t) continue;
    next_t = s.t + 0.2;
    json robots = json::array();
    for (const auto& r : s.robots) {
      robots.push_back({r.id, std::string(sim::ToString(r.kind)),
                        std::round(r.pose.x * 1000) / 1000, std::round(r.pose.y * 1000) / 1000,
                        std::round(r.pose.heading * 1000) / 1000, r.length, r.width,
                        std::string(sim::ToString(r.mode))});
    }
    json people = json::array();
    for (const auto& p : s.people) {
      people.push_back({std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000});
    }
    frames.push_back({{"t", std::round(s.t * 100) / 100}, {"r", robots}, {"p", people}});
  }
  const json data = {{"facility", facility.name}, {"outline", outline}, {"walls", walls},
                     {"places", places},          {"frames", frames},   {"summary", summary}};
  std::ofstream f(path);
  f << R"(<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>wardfleet demo replay</title>
<style>body{font-family:sans-serif;margin:10px;background:#fafafa}#c{background:#fff;border:1px solid #ccc}
#bar{margin:6px 0}#info{font-size:13px;white-space:pre}</style></head><body>
<h3>wardfleet demo: replay of the ground truth</h3>
<div id="bar"><button id="play">pause</button> speed <select id="speed"><option>1</option><option selected>2</option><option>5</option><option>10</option></select>
<input id="slider" type="range" min="0" value="0" style="width:60%"> <span id="time"></span></div>
<canvas id="c" width="1400" height="800"></canvas><div id="info"></div>
<script>
const D = )"
    << proto::DumpJson(data) << R"(;
const cv = document.getElementById('c'), g = cv.getContext('2d');
let minx=1e9,miny=1e9,maxx=-1e9,maxy=-1e9;
for (const p of D.outline) {minx=Math.min(minx,p[0]);maxx=Math.max(maxx,p[0]);miny=Math.min(miny,p[1]);maxy=Math.max(maxy,p[1]);}
const sc = Math.min((cv.width-20)/(maxx-minx),(cv.height-20)/(maxy-miny));
const X = x => 10+(x-minx)*sc, Y = y => cv.height-10-(y-miny)*sc;
const colours = {}; const palette=['#1f77b4','#ff7f0e','#2ca02c','#d62728','#9467bd','#8c564b','#e377c2','#17becf','#bcbd22','#7f7f7f'];
const slider = document.getElementById('slider'); slider.max = D.frames.length-1;
let k = 0, playing = true;
function poly(pts, fill, stroke){g.beginPath();pts.forEach((p,i)=>i?g.lineTo(X(p[0]),Y(p[1])):g.moveTo(X(p[0]),Y(p[1])));g.closePath();if(fill){g.fillStyle=fill;g.fill();}if(stroke){g.strokeStyle=stroke;g.stroke();}}
function draw(){
  g.clearRect(0,0,cv.width,cv.height);
  poly(D.outline,'#f4f4f4','#999');
  for (const w of D.walls) poly(w,'#555',null);
  g.fillStyle='#888'; g.font='9px sans-serif';
  for (const p of D.places){g.fillRect(X(p[1])-1,Y(p[2])-1,2,2);g.fillText(p[0],X(p[1])+2,Y(p[2])-2);}
  const f = D.frames[k];
  // tracks so far
  const tracks = {};
  for (let i=Math.max(0,k-300);i<=k;i++) for (const r of D.frames[i].r) (tracks[r[0]]=tracks[r[0]]||[]).push([r[2],r[3]]);
  for (const id in tracks){ if(!(id in colours)) colours[id]=palette[Object.keys(colours).length%palette.length];
    g.strokeStyle=colours[id]; g.lineWidth=1.5; g.beginPath(); tracks[id].forEach((p,i)=>i?g.lineTo(X(p[0]),Y(p[1])):g.moveTo(X(p[0]),Y(p[1]))); g.stroke(); }
  g.lineWidth=1;
  for (const r of f.r){ const [id,kind,x,y,h,l,w,mode]=r; const c=Math.cos(h),s=Math.sin(h);
    const pts=[[l/2,w/2],[-l/2,w/2],[-l/2,-w/2],[l/2,-w/2]].map(([a,b])=>[x+c*a-s*b,y+s*a+c*b]);
    poly(pts, mode==='watchdog_braking'?'#f88':colours[id]||'#36c','#000');
    g.beginPath();g.moveTo(X(x),Y(y));g.lineTo(X(x+c*l/2),Y(y+s*l/2));g.strokeStyle='#fff';g.stroke();
    g.fillStyle='#000';g.font='11px sans-serif';g.fillText(id,X(x)+4,Y(y)-4);}
  for (const p of f.p){g.beginPath();g.arc(X(p[0]),Y(p[1]),Math.max(2,0.25*sc),0,7);g.fillStyle='#e0a000';g.fill();}
  document.getElementById('time').textContent = 't = '+f.t.toFixed(1)+' s';
  slider.value = k;
}
document.getElementById('play').onclick = e => {playing=!playing; e.target.textContent = playing?'pause':'play';};
slider.oninput = () => {k = +slider.value; draw();};
document.getElementById('info').textContent = JSON.stringify(D.summary, null, 1);
let last = performance.now();
function tick(now){ if (playing && now-last > 200/(+document.getElementById('speed').value)) { last = now; k = (k+1) % D.frames.length; draw(); } requestAnimationFrame(tick); }
draw(); requestAnimationFrame(tick);
</script></body></html>
)";
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int Demo(const DemoOptions& o) {
  const auto wall_start = Clock::now();
  const bool with_jobs = o.jobs > 0;
  const double duration = o.duration.value_or(with_jobs ? 1800.0 : 60.0);
  std::error_code ec;
  fs::create_directories(o.out, ec);
  const fs::path out = o.out;
  // Without --facility: the built-in ward with start places its ISNs see (demo_facility.hpp).
  std::string facility_file = o.facility_file;
  if (facility_file.empty()) {
    facility_file = (out / "demo_facility.yaml").string();
    std::ofstream f(facility_file);
    f << WithCorridorPlaces(map::DefaultFacilityYaml());
    if (!f) {
      std::fprintf(stderr, "wardfleet: error: --out %s: cannot be written\n", o.out.c_str());
      return kExitOutputFailed;
    }
  }
  map::Facility facility;
  try {
    facility = map::LoadFacility(facility_file);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitBadInput;
  }
  const fs::path truth = out / "demo_truth.jsonl", stats = out / "demo_serve_stats.json",
                 serve_log = out / "demo_serve.log", sim_log = out / "demo_sim.log",
                 replay = out / "demo_replay.html", summary_path = out / "demo_summary.json";
  {
    std::ofstream probe(summary_path);
    if (ec || !probe) {
      std::fprintf(stderr, "wardfleet: error: --out %s: cannot be written\n", o.out.c_str());
      return kExitOutputFailed;
    }
  }
  fs::remove(truth, ec);
  fs::remove(stats, ec);
  // A domain of its own, over loopback only (the children inherit CYCLONEDDS_URI).
  const std::uint32_t domain =
      o.domain != 0 ? o.domain : 100 + static_cast<std::uint32_t>(getpid() % 100);
  setenv("CYCLONEDDS_URI", proto::LoopbackConfig(8).c_str(), 1);
  auto say = [&](const char* fmt, auto... args) {
    std::FILE* to = o.json ? stderr : stdout;
    std::fprintf(to, fmt, args...);
    std::fflush(to);
  };
  const std::string seed = std::to_string(o.seed);
  // A fresh store in --out, not the working directory's. Without jobs the robots tour the ward;
  // with jobs they are the job manager's, park at the facility's parking places and chargers,
  // and the server confirms each waiting step after the dwell (what staff do).
  const fs::path store = fs::path(o.out) / "demo_jobs.sqlite";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(store.string() + suffix, ec);
  std::vector<std::string> serve_args{"serve",        "--domain", std::to_string(domain),
                                      "--seed",       seed,       "--stats",
                                      stats.string(), "--store",  store.string()};
  std::vector<runs::TimedRequest> stream;
  if (with_jobs) {
    runs::WardSimSettings ws;
    ws.beds = (o.robots + 1) / 2;  // robot_1 a bed, robot_2 a cart, ...
    ws.carts = o.robots / 2;
    ws.jobs = o.jobs;
    ws.seed = o.seed;
    ws.mean_interarrival = o.interarrival;
    try {
      stream = runs::JobStream(facility, ws);
      const std::vector<std::string> homes = runs::Homes(facility, o.robots);
      for (int i = 0; i < o.robots; ++i) {
        serve_args.insert(serve_args.end(),
                          {"--home", "robot_" + std::to_string(i + 1) + "=" + homes[i]});
      }
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "wardfleet: error: --jobs: %s\n", e.what());
      return kExitBadInput;
    }
    char dwell[32];
    std::snprintf(dwell, sizeof dwell, "%g", std::max(o.dwell, 0.1));
    serve_args.insert(serve_args.end(), {"--auto-confirm", dwell});
  } else {
    serve_args.push_back("--tour");
  }
  std::vector<std::string> sim_args{"sim",
                                    "--domain",
                                    std::to_string(domain),
                                    "--robots",
                                    std::to_string(o.robots),
                                    "--people",
                                    std::to_string(o.people),
                                    "--seed",
                                    seed,
                                    "--truth",
                                    truth.string()};
  serve_args.insert(serve_args.end(), {"--facility", facility_file});
  sim_args.insert(sim_args.end(), {"--facility", facility_file});
  if (o.facility_file.empty()) {
    // The mix: beds and carts in turn (robot_1 a bed, robot_2 a cart, ...), at the corridor
    // places west to east, then the lift lobbies and radiology.
    const char* starts[] = {"corridor_01", "corridor_03", "corridor_05", "corridor_07",
                            "corridor_02", "corridor_04", "corridor_06", "corridor_08",
                            "lift_a",      "lift_b",      "radiology"};
    if (o.robots > static_cast<int>(std::size(starts))) {
      std::fprintf(stderr,
                   "wardfleet: error: --robots %d: the built-in ward has %zu places its "
                   "ISNs see to start robots at; give a --facility for more\n",
                   o.robots, std::size(starts));
      return kExitBadInput;
    }
    for (int i = 0; i < o.robots; ++i) {
      sim_args.push_back("--robot");
      sim_args.push_back("robot_" + std::to_string(i + 1) + "=" + (i % 2 == 0 ? "bed" : "cart") +
                         "@" + starts[i]);
    }
  }
  say("wardfleet demo: %d robots, %d people, %.0f s on domain %u (loopback); logs in %s/\n",
      o.robots, o.people, duration, domain, o.out.c_str());
  if (with_jobs) {
    say("  %d jobs, one every %.0f s on average, confirmed by staff after %.0f s\n", o.jobs,
        o.interarrival, o.dwell);
  }

  std::optional<ChildProcess> serve, sim;
  try {
    serve.emplace("/proc/self/exe", serve_args, serve_log);
    // The server builds its route planners first (seconds); the simulator starts when it serves.
    const auto ready_by = Clock::now() + std::chrono::seconds(120);
    while (CountOccurrences(ReadText(serve_log), "event=serving") == 0) {
      if (!serve->running() || Clock::now() > ready_by) {
        std::fprintf(stderr, "wardfleet: error: serve did not start (%s); see %s\n",
                     serve->Describe().c_str(), serve_log.c_str());
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    sim.emplace("/proc/self/exe", sim_args, sim_log);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return 1;
  }
  const auto start = Clock::now();
  auto next_report = start + std::chrono::seconds(5);
  bool failed = false;
  // The hospital system's side: requests as they fall due, once every robot is a job robot (the
  // server adds one when it has localised it; before, a request would find no robot to serve it).
  std::optional<proto::Participant> participant;
  std::optional<DemoJobs> jobs;
  std::optional<Clock::time_point> stream_start;
  try {
    if (with_jobs) {
      participant.emplace(domain);
      jobs.emplace(*participant, stream);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wardfleet: error: DDS: %s\n", e.what());
    return 1;
  }
  while (Clock::now() - start < std::chrono::duration<double>(duration)) {
    if (!serve->running() || !sim->running()) {
      failed = true;
      break;
    }
    if (jobs) {
      if (!stream_start && CountOccurrences(ReadText(serve_log), "event=job_robot ") >= o.robots) {
        stream_start = Clock::now();
      }
      if (stream_start) {
        jobs->Step(std::chrono::duration<double>(Clock::now() - *stream_start).count());
        if (jobs->Done()) break;
      }
    }
    if (Clock::now() >= next_report) {
      const std::string log = ReadText(serve_log);
      const double t = std::chrono::duration<double>(Clock::now() - start).count();
      if (jobs) {
        say("  t = %4.0f s: %zu of %zu jobs accepted, %d done; %ld overruns, %ld warnings\n", t,
            jobs->accepted().size(), jobs->requested(), jobs->finished(),
            CountOccurrences(log, "event=overrun"), CountOccurrences(log, " warning "));
      } else {
        say("  t = %3.0f s: %ld goals sent, %ld reached, %ld overruns, %ld warnings\n", t,
            CountOccurrences(log, "event=goal "), CountOccurrences(log, "event=arrived"),
            CountOccurrences(log, "event=overrun"), CountOccurrences(log, " warning "));
      }
      next_report += std::chrono::seconds(5);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  // The server brakes every robot and writes its stats; then the simulator closes its truth log.
  const double stop_at = std::chrono::duration<double>(Clock::now() - start).count();
  serve->Signal(SIGTERM);
  if (!serve->Wait(10.0)) serve->Signal(SIGKILL);
  serve->Wait(5.0);
  sim->Signal(SIGTERM);
  if (!sim->Wait(10.0)) sim->Signal(SIGKILL);
  sim->Wait(5.0);
  if (failed || !serve->ok() || !sim->ok()) {
    std::fprintf(stderr, "wardfleet: error: serve %s, sim %s before the end; see %s and %s\n",
                 serve->Describe().c_str(), sim->Describe().c_str(), serve_log.c_str(),
                 sim_log.c_str());
    return 1;
  }

  // The figures: the truth (what happened) and the server's stats (what it did).
  std::vector<sim::TruthSample> samples;
  json server;
  try {
    samples = sim::ReadTruth(truth.string());
    std::ifstream f(stats);
    server = json::parse(f);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wardfleet: error: reading the run's results: %s\n", e.what());
    return 1;
  }
  const sim::TruthSummary t = sim::SummariseTruth(samples, facility);
  // The firmware's longest command gap up to the moment the server was told to stop (after it
  // exits, every robot's gap grows until the simulator stops too: that one is not the server's).
  std::map<std::string, double> gap_in_run;
  for (const sim::TruthSample& s : samples) {
    if (s.t > stop_at) break;
    for (const auto& r : s.robots) gap_in_run[r.id] = r.longest_command_gap;
  }
  std::map<std::string, json> per_server;
  for (const json& r : server["robots"]) per_server[r["id"].get<std::string>()] = r;
  json robots = json::array();
  std::vector<double> rates;
  double max_gap = 0.0, max_server_gap = 0.0;
  for (const sim::RobotTruthSummary& r : t.robots) {
    const json s = per_server.count(r.id) ? per_server[r.id] : json::object();
    const double rate = s.value("command_rate_hz", 0.0);
    rates.push_back(rate);
    const double gap = gap_in_run.count(r.id) ? gap_in_run[r.id] : r.longest_command_gap;
    max_gap = std::max(max_gap, gap);
    max_server_gap = std::max(max_server_gap, s.value("max_command_gap_s", 0.0));
    std::string kind = "bed";
    if (!samples.empty()) {
      for (const auto& tr : samples.back().robots) {
        if (tr.id == r.id) kind = sim::ToString(tr.kind);
      }
    }
    robots.push_back({{"id", r.id},
                      {"kind", kind},
                      {"distance_m", r.distance_driven},
                      {"goals_reached", s.value("goals_reached", 0)},
                      {"goals_total", s.value("goals_total", 0)},
                      {"commands", s.value("commands", 0)},
                      {"command_rate_hz", rate},
                      {"max_command_gap_s", gap},
                      {"server_max_command_gap_s", s.value("max_command_gap_s", 0.0)},
                      {"delay_ms", s.contains("delay_ms") ? s["delay_ms"] : json(nullptr)},
                      {"fallbacks", s.value("fallbacks", 0)},
                      {"longest_watchdog_braking_s", r.longest_watchdog_braking},
                      {"final_mode", std::string(sim::ToString(r.final_mode))}});
  }
  const Percentiles rate = Summarise(rates);
  std::vector<double> sorted_rates = rates;
  std::sort(sorted_rates.begin(), sorted_rates.end());
  json collisions = json::array();
  for (const auto& c : t.collisions) {
    collisions.push_back({{"t", c.t}, {"kind", c.kind}, {"a", c.a}, {"b", c.b}});
  }
  json summary = {
      {"robots_count", o.robots},
      {"duration_s", t.duration},
      {"seed", o.seed},
      {"facility", facility.name},
      {"collisions", static_cast<int>(t.collisions.size())},
      {"collision_events", collisions},
      {"min_clearance_robots", Finite(t.min_robot_robot_clearance)},
      {"min_clearance_people", Finite(t.min_robot_person_clearance)},
      {"min_clearance_walls", Finite(t.min_wall_clearance)},
      {"goals_reached", server.value("goals_reached", 0)},
      {"goals_total", server.value("goals_total", 0)},
      {"cycle_time_ms", server.value("cycle_time_ms", json::object())},
      {"command_rate_hz",
       {{"min", sorted_rates.empty() ? 0.0 : sorted_rates.front()}, {"median", rate.median}}},
      {"max_command_gap_s", max_gap},
      {"server_max_command_gap_s", max_server_gap},
      {"cycles", server.value("cycles", 0)},
      {"overruns", server.value("overruns", 0)},
      {"dropped", server.value("dropped", json::object())},
      {"isn_data_age_ms", server.value("isn_data_age_ms", json::object())},
      {"distance_m",
       [&] {
         double d = 0;
         for (const auto& r : t.robots) d += r.distance_driven;
         return d;
       }()},
      {"robots", robots},
      {"replay", replay.string()}};
  if (jobs) {
    try {
      summary.update(
          SummariseJobs(store.string(), *jobs, stop_at, server.value("jobs", json::object())));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "wardfleet: error: reading the job store %s: %s\n", store.c_str(),
                   e.what());
      return 1;
    }
    summary["sim_time_s"] = std::round(10.0 * stop_at) / 10.0;
    summary["wall_time_s"] =
        std::round(100.0 * std::chrono::duration<double>(Clock::now() - wall_start).count()) /
        100.0;
  }
  try {
    WriteReplay(replay, facility, samples, summary);
    std::ofstream(summary_path) << proto::DumpJson(summary, 2) << '\n';
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitOutputFailed;
  }
  if (o.json) {
    std::printf("%s\n", proto::DumpJson(summary).c_str());
    return 0;
  }
  std::printf("\n%-10s %-5s %9s %7s %9s %8s %8s %9s %9s\n", "robot", "kind", "dist_m", "goals",
              "cmd_hz", "gap_s", "delay_ms", "fallback", "watchdog");
  for (const json& r : robots) {
    std::printf(
        "%-10s %-5s %9.1f %3d/%-3d %9.1f %8.2f %8s %9d %9.2f\n", r["id"].get<std::string>().c_str(),
        r["kind"].get<std::string>().c_str(), r["distance_m"].get<double>(),
        r["goals_reached"].get<int>(), r["goals_total"].get<int>(),
        r["command_rate_hz"].get<double>(), r["max_command_gap_s"].get<double>(),
        r["delay_ms"].is_number()
            ? std::to_string(static_cast<int>(std::lround(r["delay_ms"].get<double>()))).c_str()
            : "-",
        r["fallbacks"].get<int>(), r["longest_watchdog_braking_s"].get<double>());
  }
  auto clearance = [](const json& v) { return v.is_number() ? v.get<double>() : -1.0; };
  std::printf(
      "\n%.0f s, %d robots: %zu collisions; least clearance robot-robot %.2f m, "
      "robot-person %.2f m, robot-wall %.2f m; goals %d of %d; cycle work median %.2f ms, "
      "p99 %.2f ms, max %.2f ms; %ld overruns; longest command gap %.2f s\nreplay: %s\n",
      t.duration, o.robots, t.collisions.size(), clearance(summary["min_clearance_robots"]),
      clearance(summary["min_clearance_people"]), clearance(summary["min_clearance_walls"]),
      summary["goals_reached"].get<int>(), summary["goals_total"].get<int>(),
      server["cycle_time_ms"].value("median", 0.0), server["cycle_time_ms"].value("p99", 0.0),
      server["cycle_time_ms"].value("max", 0.0), server.value("overruns", 0L), max_gap,
      replay.c_str());
  for (const auto& c : t.collisions) {
    std::printf("  collision at %.1f s: %s %s / %s\n", c.t, c.kind.c_str(), c.a.c_str(),
                c.b.c_str());
  }
  if (jobs) {
    auto figure = [&](const char* key, const char* stat) {
      const json& v = summary[key][stat];
      return v.is_number() ? v.get<double>() : -1.0;
    };
    std::printf(
        "jobs: %d of %d completed, %d failed, %d unfinished, %d lost, %d rejected; "
        "%d deadlocks; completion mean %.0f s, p95 %.0f s; waiting mean %.0f s; travel "
        "mean %.0f s; %.1f jobs per hour\nutilisation:",
        summary["jobs_completed"].get<int>(), summary["jobs_total"].get<int>(),
        summary["jobs_failed"].get<int>(), summary["jobs_unfinished"].get<int>(),
        summary["jobs_lost"].get<int>(), summary["jobs_rejected"].get<int>(),
        summary["deadlocks"].get<int>(), figure("completion_time_s", "mean"),
        figure("completion_time_s", "p95"), figure("waiting_time_s", "mean"),
        figure("travel_time_s", "mean"), summary["jobs_per_hour"].get<double>());
    for (const auto& [id, u] : summary["utilisation"].items()) {
      std::printf(" %s %.2f", id.c_str(), u.get<double>());
    }
    std::printf("\n");
    for (const auto& [request, reason] : summary["rejections"].items()) {
      std::printf("  rejected %s: %s\n", request.c_str(), reason.get<std::string>().c_str());
    }
  }
  return 0;
}

}  // namespace wardfleet::cli
