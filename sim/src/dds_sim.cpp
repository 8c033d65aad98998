#include "wardfleet/sim/dds_sim.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>

#include "wardfleet/proto/dds.hpp"
#include "wardfleet/sim/isn_sensor.hpp"
#include "wardfleet/sim/people.hpp"
#include "wardfleet/sim/truth.hpp"

namespace wardfleet::sim {

namespace {

using SteadyClock = std::chrono::steady_clock;

constexpr double kTick = 0.01;           // s: the plant runs 10 ms at a time (1 ms sub-steps)
constexpr int kOdometryEveryTicks = 2;   // 50 Hz
constexpr int kTruthEveryTicks = 5;      // 20 Hz
constexpr double kPositionNoise = 0.03;  // m, ISN detections, per axis
constexpr double kHeadingNoise = 0.02;   // rad
constexpr double kMinLatency = 0.020;    // s, ISN frame from measurement to sending
constexpr double kMaxLatency = 0.050;
constexpr double kBedHeight = 0.9;  // m, what the ISN clouds see
constexpr double kCartHeight = 1.1;

wardfleet_msg_RobotMode ToMessage(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return wardfleet_msg_MODE_IDLE;
    case Mode::kDriving:
      return wardfleet_msg_MODE_DRIVING;
    case Mode::kWatchdogBraking:
      return wardfleet_msg_MODE_WATCHDOG_BRAKING;
  }
  return wardfleet_msg_MODE_ERROR;
}

std::int64_t Nanoseconds(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

struct RobotRuntime {
  SimRobot robot;
  std::shared_ptr<spdlog::logger> log;
  Mode logged_mode = Mode::kIdle;
};

struct IsnRuntime {
  const map::IsnMount* mount;
  IsnSensor sensor;
  std::mt19937_64 rng;
  double next_detection = 0.0;
  double next_cloud = 0.0;
  std::optional<double> silent_from;
  bool silence_logged = false;
};

// A frame measured and waiting out its latency.
struct Frame {
  double send_at = 0.0;
  std::size_t isn = 0;
  std::int64_t stamp_ns = 0;
  bool cloud = false;
  std::vector<wardfleet_msg_Detection> detections;
  std::vector<wardfleet_msg_Point3f> points;
};

// Logs the first few of a repeated event, then every hundredth.
bool Worth(int count) { return count <= 5 || count % 100 == 0; }

}  // namespace

IsnSilence ParseIsnSilence(std::string_view text) {
  const std::string quoted = "--silence-isn '" + std::string(text) + "'";
  const auto at = text.rfind('@');
  if (at == std::string_view::npos || at == 0) {
    throw std::invalid_argument(quoted + ": expected ISN_ID@SECONDS, e.g. isn_03@5");
  }
  IsnSilence s;
  s.isn_id = std::string(text.substr(0, at));
  const std::string seconds(text.substr(at + 1));
  std::size_t used = 0;
  try {
    s.at = std::stod(seconds, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != seconds.size() || !std::isfinite(s.at) || s.at < 0.0) {
    throw std::invalid_argument(quoted + ": '" + seconds + "' is not a time >= 0 in seconds");
  }
  return s;
}

void Validate(const WardSimOptions& o) {
  if (o.people < 0) {
    throw std::invalid_argument("--people " + std::to_string(o.people) + " is negative");
  }
  if (!std::isfinite(o.duration) || o.duration < 0.0) {
    throw std::invalid_argument("--duration " + std::to_string(o.duration) +
                                " is not a time >= 0 (0: until stopped)");
  }
  if (o.cloud_pixels < 1 || o.cloud_pixels > 2000) {
    throw std::invalid_argument("cloud_pixels " + std::to_string(o.cloud_pixels) +
                                " is outside [1, 2000]");
  }
  if (!std::isfinite(o.max_clock_offset) || o.max_clock_offset < 0.0) {
    throw std::invalid_argument("max_clock_offset " + std::to_string(o.max_clock_offset) +
                                " is not >= 0");
  }
  for (const IsnSilence& s : o.silences) {
    const bool known = std::any_of(o.facility.isns.begin(), o.facility.isns.end(),
                                   [&](const map::IsnMount& m) { return m.id == s.isn_id; });
    if (!known) {
      throw std::invalid_argument("--silence-isn: facility '" + o.facility.name + "' has no ISN '" +
                                  s.isn_id + "'");
    }
  }
  PlanRobots(o.facility, o.robots, o.robot_specs);
}

int RunWardSim(const WardSimOptions& o, const std::atomic<bool>& stop) {
  Validate(o);
  auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto log = std::make_shared<spdlog::logger>("sim", sink);

  std::mt19937_64 rng(o.seed);
  const auto seed_of = [&rng] { return static_cast<std::uint64_t>(rng()); };

  std::vector<RobotRuntime> robots;
  std::uniform_real_distribution<double> offset(-o.max_clock_offset, o.max_clock_offset);
  for (const RobotSetup& r : PlanRobots(o.facility, o.robots, o.robot_specs)) {
    const double clock_offset = offset(rng);
    const double battery = std::uniform_real_distribution<double>(0.7, 1.0)(rng);
    robots.push_back({SimRobot(r.id, r.params, r.start, clock_offset, seed_of(), battery),
                      std::make_shared<spdlog::logger>(r.id, sink), Mode::kIdle});
    robots.back().log->info("{} at {} ({:.2f}, {:.2f}, {:.0f} deg), clock offset {:+.3f} s",
                            ToString(r.params.kind), r.place, r.start.x, r.start.y,
                            r.start.heading * 180.0 / std::numbers::pi, clock_offset);
    if (!r.seen) {
      robots.back().log->warn(
          "{} stands where no ISN sees it: a server cannot localise it until it is moved into "
          "an ISN's field of view (docs/server.md, \"Where robots can start\")",
          r.place);
    }
  }
  std::map<std::string, std::size_t, std::less<>> robot_index;
  for (std::size_t i = 0; i < robots.size(); ++i) robot_index[robots[i].robot.id()] = i;

  const Walkways walkways(o.facility);
  std::vector<Person> people;
  std::vector<controller::ConvexPolygon> outlines;  // the robots' footprints, each tick
  for (int i = 0; i < o.people; ++i) people.emplace_back(walkways, seed_of());

  IsnSensorSettings sensor_settings;
  sensor_settings.pixels_x = sensor_settings.pixels_y = o.cloud_pixels;
  std::vector<IsnRuntime> isns;
  for (const map::IsnMount& mount : o.facility.isns) {
    IsnRuntime isn{&mount,
                   IsnSensor(o.facility, mount, sensor_settings, seed_of()),
                   std::mt19937_64(seed_of()),
                   0.0,
                   0.0,
                   std::nullopt,
                   false};
    // Staggered: the ISNs are not synchronised with each other.
    isn.next_detection =
        std::uniform_real_distribution<double>(0.0, 1.0 / mount.detection_rate)(isn.rng);
    isn.next_cloud = std::uniform_real_distribution<double>(0.0, 1.0 / mount.cloud_rate)(isn.rng);
    for (const IsnSilence& s : o.silences) {
      if (s.isn_id == mount.id) isn.silent_from = std::min(isn.silent_from.value_or(s.at), s.at);
    }
    isns.push_back(std::move(isn));
  }

  std::ofstream truth;
  if (!o.truth_path.empty()) {
    truth.open(o.truth_path);
    if (!truth) throw std::runtime_error(o.truth_path + ": cannot write the truth log");
  }

  proto::Participant participant = o.dds_config.empty()
                                       ? proto::Participant(o.domain)
                                       : proto::Participant(o.domain, o.dds_config);
  proto::Writer<wardfleet_msg_RobotInfo> info_writer(participant, proto::Topic::kRobotInfo);
  proto::Writer<wardfleet_msg_RobotOdometry> odometry_writer(participant,
                                                             proto::Topic::kRobotOdometry);
  proto::Writer<wardfleet_msg_IsnDetections> detection_writer(participant,
                                                              proto::Topic::kIsnDetections);
  proto::Writer<wardfleet_msg_IsnCloud> cloud_writer(participant, proto::Topic::kIsnCloud);
  proto::Reader<wardfleet_msg_ControlCommand> command_reader(participant,
                                                             proto::Topic::kControlCommand);
  proto::WaitSet waitset(participant);
  waitset.Attach(command_reader.ReadCondition(), 1);

  for (RobotRuntime& r : robots) {
    wardfleet_msg_RobotInfo info{};
    proto::SetId(info.robot_id, r.robot.id());
    const RobotParams& p = r.robot.params();
    info.kind = p.kind == RobotKind::kBed ? wardfleet_msg_ROBOT_BED : wardfleet_msg_ROBOT_CART;
    info.length = p.geometry.length;
    info.width = p.geometry.width;
    info.l_f = p.geometry.l_f;
    info.l_r = p.geometry.l_r;
    info.emergency_deceleration = p.emergency_deceleration;
    info.either_end_leads = p.either_end_leads;
    if (!info_writer.Write(info)) r.log->error("RobotInfo not written");
  }
  log->info("{} robots, {} people, {} ISNs on domain {}, facility '{}'{}", robots.size(),
            people.size(), isns.size(), o.domain, o.facility.name,
            o.duration > 0 ? fmt::format(", for {} s", o.duration) : std::string());

  const auto start = SteadyClock::now();
  const std::int64_t start_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(start.time_since_epoch()).count();
  const auto elapsed = [&start] {
    return std::chrono::duration<double>(SteadyClock::now() - start).count();
  };
  int unknown_commands = 0;
  const auto take_commands = [&] {
    const double receipt = elapsed();
    std::map<std::size_t, std::vector<Command>> batches;
    command_reader.Take([&](const wardfleet_msg_ControlCommand& m, const dds_sample_info_t&) {
      const auto it = robot_index.find(proto::IdView(m.robot_id));
      if (it == robot_index.end()) {
        if (Worth(++unknown_commands)) {
          log->debug("command for '{}', not a robot of this simulator", proto::IdView(m.robot_id));
        }
        return;
      }
      batches[it->second].push_back(
          {m.seq, m.a_f, m.a_r, m.delta_f, m.delta_r, static_cast<std::uint32_t>(m.valid_for_ms)});
    });
    for (auto& [i, batch] : batches) robots[i].robot.Deliver(std::move(batch), receipt);
  };

  std::vector<Frame> frames;
  std::vector<BoxObject> boxes;
  int invalid_logged = 0, stale_logged = 0;
  double behind_logged_at = -1e9;
  for (std::int64_t tick = 1; !stop.load(); ++tick) {
    const double t = static_cast<double>(tick) * kTick;
    if (o.duration > 0.0 && t > o.duration + 1e-9) break;
    // Wait for the end of this tick, taking commands as they arrive (stamped on receipt).
    const auto deadline =
        start + std::chrono::duration_cast<SteadyClock::duration>(std::chrono::duration<double>(t));
    for (auto now = SteadyClock::now(); now < deadline && !stop.load(); now = SteadyClock::now()) {
      if (!waitset.Wait(deadline - now).empty()) take_commands();
    }
    take_commands();
    if (const double late = elapsed() - t; late > 0.2 && t - behind_logged_at > 10.0) {
      log->warn("running {:.0f} ms behind real time", late * 1e3);
      behind_logged_at = t;
    }

    for (RobotRuntime& r : robots) {
      for (const SimRobot::Delivery& d : r.robot.Advance(t)) {
        if (d.verdict == Verdict::kInvalid && Worth(++invalid_logged)) {
          r.log->warn("rejected {} ({} rejected so far)", d.why, r.robot.firmware().invalid());
        } else if (d.verdict == Verdict::kStale && Worth(++stale_logged)) {
          r.log->info("discarded {} ({} so far)", d.why, r.robot.firmware().stale());
        }
      }
      const Mode mode = r.robot.firmware().mode();
      if (mode != r.logged_mode) {
        if (mode == Mode::kWatchdogBraking) {
          r.log->warn(
              "watchdog: no valid command for {:.2f} s, braking at {:.1f} m/s^2 from "
              "{:.2f} m/s",
              r.robot.params().watchdog_timeout, r.robot.params().emergency_deceleration,
              0.5 * (r.robot.v_f() + r.robot.v_r()));
        } else {
          r.log->info(
              "{} (command {})", ToString(mode),
              r.robot.firmware().last_command() ? r.robot.firmware().last_command()->seq : 0);
        }
        r.logged_mode = mode;
      }
    }
    // People give way to the robots in their path (Person::WalkOn).
    outlines.clear();
    for (const RobotRuntime& r : robots) {
      const RobotParams& p = r.robot.params();
      outlines.push_back(controller::ConvexPolygon::Rectangle(r.robot.pose(), p.geometry.length,
                                                              p.geometry.width));
    }
    for (Person& p : people) p.WalkOn(kTick, outlines);

    // The ISNs measure what is there now and send it after their latency.
    boxes.clear();
    for (const RobotRuntime& r : robots) {
      const RobotParams& p = r.robot.params();
      boxes.push_back({r.robot.pose(), p.geometry.length, p.geometry.width,
                       p.kind == RobotKind::kBed ? kBedHeight : kCartHeight});
    }
    for (const Person& p : people) {
      boxes.push_back(BoxObject::Person({p.position().x(), p.position().y(), p.heading()}));
    }
    for (std::size_t k = 0; k < isns.size(); ++k) {
      IsnRuntime& isn = isns[k];
      if (isn.silent_from && t >= *isn.silent_from) {
        if (!isn.silence_logged) {
          log->warn("ISN {} silenced at {:.2f} s (--silence-isn)", isn.mount->id, t);
          isn.silence_logged = true;
        }
        continue;
      }
      std::normal_distribution<double> noise(0.0, 1.0);
      std::uniform_real_distribution<double> latency(kMinLatency, kMaxLatency);
      if (t >= isn.next_detection) {
        isn.next_detection += 1.0 / isn.mount->detection_rate;
        Frame f;
        f.isn = k;
        f.stamp_ns = start_ns + Nanoseconds(t);
        f.send_at = t + latency(isn.rng);
        for (std::size_t b = 0; b < boxes.size(); ++b) {
          const BoxObject& box = boxes[b];
          if (!isn.mount->Sees({box.pose.x, box.pose.y, 0.0})) continue;
          wardfleet_msg_Detection d{};
          const bool is_robot = b < robots.size();
          d.object_class = !is_robot ? wardfleet_msg_OBJECT_PERSON
                           : robots[b].robot.params().kind == RobotKind::kBed
                               ? wardfleet_msg_OBJECT_BED
                               : wardfleet_msg_OBJECT_CART;
          if (is_robot) proto::SetId(d.robot_id, robots[b].robot.id());
          d.x = box.pose.x + kPositionNoise * noise(isn.rng);
          d.y = box.pose.y + kPositionNoise * noise(isn.rng);
          d.heading = controller::WrapAngle(box.pose.heading + kHeadingNoise * noise(isn.rng));
          d.length = box.length;
          d.width = box.width;
          d.cov_xx = d.cov_yy = kPositionNoise * kPositionNoise;
          f.detections.push_back(d);
        }
        frames.push_back(std::move(f));
      }
      if (t >= isn.next_cloud) {
        isn.next_cloud += 1.0 / isn.mount->cloud_rate;
        const map::PointCloud cloud = isn.sensor.Capture(t, boxes);
        Frame f;
        f.isn = k;
        f.cloud = true;
        f.stamp_ns = start_ns + Nanoseconds(t);
        f.send_at = t + latency(isn.rng);
        f.points.reserve(cloud.points.size());
        for (const Eigen::Vector3f& p : cloud.points) f.points.push_back({p.x(), p.y(), p.z()});
        frames.push_back(std::move(f));
      }
    }

    // Frames whose latency is over go out, unless their ISN has been silenced since.
    std::stable_sort(frames.begin(), frames.end(),
                     [](const Frame& a, const Frame& b) { return a.send_at < b.send_at; });
    std::size_t sent = 0;
    for (; sent < frames.size() && frames[sent].send_at <= t; ++sent) {
      const Frame& f = frames[sent];
      const IsnRuntime& isn = isns[f.isn];
      if (isn.silent_from && t >= *isn.silent_from) continue;
      if (f.cloud) {
        proto::Sample<wardfleet_msg_IsnCloud> msg(proto::Topic::kIsnCloud);
        proto::SetId(msg->isn_id, isn.mount->id);
        msg->stamp_ns = f.stamp_ns;
        msg->origin_x = isn.mount->position.x();
        msg->origin_y = isn.mount->position.y();
        msg->origin_z = isn.mount->position.z();
        proto::AssignSequence(msg->points, std::span<const wardfleet_msg_Point3f>(f.points));
        if (!cloud_writer.Write(*msg)) log->error("ISN {}: cloud not written", isn.mount->id);
      } else {
        proto::Sample<wardfleet_msg_IsnDetections> msg(proto::Topic::kIsnDetections);
        proto::SetId(msg->isn_id, isn.mount->id);
        msg->stamp_ns = f.stamp_ns;
        proto::AssignSequence(msg->detections,
                              std::span<const wardfleet_msg_Detection>(f.detections));
        if (!detection_writer.Write(*msg)) {
          log->error("ISN {}: detections not written", isn.mount->id);
        }
      }
    }
    frames.erase(frames.begin(), frames.begin() + static_cast<std::ptrdiff_t>(sent));

    if (tick % kOdometryEveryTicks == 0) {
      for (RobotRuntime& r : robots) {
        const OdometryReading reading = r.robot.Measure();
        wardfleet_msg_RobotOdometry m{};
        proto::SetId(m.robot_id, r.robot.id());
        m.stamp_ns = start_ns + Nanoseconds(reading.stamp);
        m.v_f = reading.v_f;
        m.v_r = reading.v_r;
        m.delta_f = reading.delta_f;
        m.delta_r = reading.delta_r;
        m.mode = ToMessage(reading.mode);
        m.battery = reading.battery;
        m.last_command_seq = reading.last_command_seq;
        m.last_command_applied_ns =
            reading.last_command_seq ? start_ns + Nanoseconds(reading.last_command_applied) : 0;
        if (!odometry_writer.Write(m)) r.log->error("odometry not written");
      }
    }
    if (truth.is_open() && tick % kTruthEveryTicks == 0) {
      TruthSample s;
      s.t = t;
      for (const RobotRuntime& r : robots) {
        const RobotParams& p = r.robot.params();
        s.robots.push_back({r.robot.id(), p.kind, p.geometry.length, p.geometry.width,
                            r.robot.pose(), r.robot.v_f(), r.robot.v_r(), r.robot.delta_f(),
                            r.robot.delta_r(), r.robot.firmware().mode(),
                            r.robot.firmware().LongestCommandGap(r.robot.Clock(t))});
      }
      for (const Person& p : people) s.people.push_back(p.position());
      truth << TruthLine(s) << '\n';
    }
  }
  if (truth.is_open()) {
    truth.flush();
    if (!truth) throw std::runtime_error(o.truth_path + ": writing the truth log failed");
  }
  for (const RobotRuntime& r : robots) {
    const Firmware& fw = r.robot.firmware();
    r.log->info(
        "stopped: {} commands applied, {} stale, {} rejected, {} superseded; longest gap "
        "{:.3f} s; driven {:.2f} m",
        fw.applied(), fw.stale(), fw.invalid(), fw.superseded(),
        fw.LongestCommandGap(r.robot.Clock(r.robot.time())), r.robot.distance_driven());
  }
  log->info("stopped after {:.2f} s", elapsed());
  return 0;
}

}  // namespace wardfleet::sim
