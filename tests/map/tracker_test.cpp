#include "wardfleet/map/tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace wardfleet::map {
namespace {

constexpr double kPi = std::numbers::pi;

double Wrap(double a) { return std::remainder(a, 2.0 * kPi); }

// --- Ground truth ------------------------------------------------------------------------------

struct TruthState {
  Vec2 position = Vec2::Zero();
  double heading = 0.0;    // direction of motion and of the body (rad)
  double speed = 0.0;      // m/s
  double turn_rate = 0.0;  // rad/s
};

// An object that moves by segments of constant acceleration and turn rate, integrated at 1 ms;
// after the last segment it goes on straight at its last speed.
class SimObject {
 public:
  static constexpr double kStep = 0.001;

  SimObject(ObjectClass object_class, double length, double width, Vec2 start, double heading,
            double speed, int robot_id = -1)
      : object_class_(object_class), length_(length), width_(width), robot_id_(robot_id) {
    samples_.push_back({start, heading, speed, 0.0});
  }

  SimObject& Then(double duration, double accel, double turn_rate) {
    const int steps = static_cast<int>(std::lround(duration / kStep));
    for (int i = 0; i < steps; ++i) {
      TruthState s = samples_.back();
      const double v0 = s.speed;
      s.speed = std::max(0.0, v0 + accel * kStep);
      const double h_mid = s.heading + 0.5 * turn_rate * kStep;
      s.position += 0.5 * (v0 + s.speed) * kStep * Vec2(std::cos(h_mid), std::sin(h_mid));
      s.heading += turn_rate * kStep;
      s.turn_rate = turn_rate;
      samples_.push_back(s);
    }
    return *this;
  }

  TruthState At(double t) const {
    const double end = static_cast<double>(samples_.size() - 1) * kStep;
    if (t <= end) {
      const auto i = static_cast<std::size_t>(std::lround(std::max(0.0, t) / kStep));
      return samples_[std::min(i, samples_.size() - 1)];
    }
    TruthState s = samples_.back();
    s.position += (t - end) * s.speed * Vec2(std::cos(s.heading), std::sin(s.heading));
    s.turn_rate = 0.0;
    return s;
  }

  ObjectClass object_class() const { return object_class_; }
  double length() const { return length_; }
  double width() const { return width_; }
  int robot_id() const { return robot_id_; }

 private:
  ObjectClass object_class_;
  double length_, width_;
  int robot_id_;
  std::vector<TruthState> samples_;
};

// --- Sensors -----------------------------------------------------------------------------------

struct Isn {
  int id = 0;
  double x0 = 0.0, x1 = 0.0, y0 = 0.0, y1 = 0.0;  // field of view on the floor (m)
  double phase = 0.0;                             // s, offset of its 10 Hz frames
  bool Sees(const Vec2& p) const {
    return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
  }
};

bool SeenByAny(const std::vector<Isn>& isns, const Vec2& p) {
  return std::any_of(isns.begin(), isns.end(), [&](const Isn& s) { return s.Sees(p); });
}

struct SensorModel {
  double period = 0.1;              // s (10 Hz)
  double stamp_jitter = 0.002;      // s, uniform +-
  double position_sigma = 0.03;     // m
  double box_heading_sigma = 0.03;  // rad, beds, carts and robots
  double detection_probability = 0.97;
  double misclassification = 0.05;  // probability of a random wrong class
  double clutter_per_frame = 0.0;   // mean number of false positives per frame (Poisson)
  double latency_min = 0.02, latency_max = 0.05;  // s, stamp to arrival
};

struct SimFrame {
  double arrival = 0.0;
  int isn_id = 0;
  double stamp = 0.0;
  std::vector<Detection> detections;
};

// The three ISNs of the 20 m x 3 m corridor: overlaps of 3.5 m, 10 Hz frames at different phases.
std::vector<Isn> CorridorIsns() {
  // ISN 1 runs 13 ms behind ISN 0: with 20-50 ms latency their frames often arrive swapped.
  return {{0, -0.5, 9.0, -1.5, 1.5, 0.000},
          {1, 5.5, 14.5, -1.5, 1.5, 0.013},
          {2, 11.0, 20.5, -1.5, 1.5, 0.051}};
}

Detection Clutter(const Isn& isn, const SensorModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(isn.x0, isn.x1), uy(isn.y0, isn.y1), uh(-kPi, kPi);
  std::uniform_int_distribution<int> cls(0, kNumObjectClasses - 2);  // not "other"
  Detection d;
  d.object_class = static_cast<ObjectClass>(cls(rng));
  d.position = Vec2(ux(rng), uy(rng));
  d.heading = uh(rng);
  d.position_covariance = Eigen::Matrix2d::Identity() * m.position_sigma * m.position_sigma;
  return d;
}

std::vector<SimFrame> SimulateFrames(const std::vector<Isn>& isns,
                                     const std::vector<SimObject>& objects, const SensorModel& m,
                                     double t_end, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0), jitter(-m.stamp_jitter, m.stamp_jitter);
  std::uniform_real_distribution<double> latency(m.latency_min, m.latency_max), uh(-kPi, kPi);
  std::uniform_int_distribution<int> other_class(1, kNumObjectClasses - 1);
  std::poisson_distribution<int> clutter(std::max(m.clutter_per_frame, 1e-12));
  std::vector<SimFrame> frames;
  for (const Isn& isn : isns) {
    for (int k = 0;; ++k) {
      const double stamp = isn.phase + k * m.period + jitter(rng);
      if (stamp > t_end) break;
      if (stamp < 0.0) continue;
      SimFrame f;
      f.isn_id = isn.id;
      f.stamp = stamp;
      f.arrival = stamp + latency(rng);
      for (const SimObject& o : objects) {
        const TruthState s = o.At(stamp);
        if (!isn.Sees(s.position) || unit(rng) > m.detection_probability) continue;
        Detection d;
        d.object_class = o.object_class();
        if (unit(rng) < m.misclassification) {
          d.object_class = static_cast<ObjectClass>(
              (static_cast<int>(o.object_class()) + other_class(rng)) % kNumObjectClasses);
        }
        d.position = s.position + m.position_sigma * Vec2(noise(rng), noise(rng));
        d.position_covariance = Eigen::Matrix2d::Identity() * m.position_sigma * m.position_sigma;
        if (o.object_class() == ObjectClass::kPerson) {
          d.heading = uh(rng);  // meaningless for people
        } else {
          d.heading = s.heading + m.box_heading_sigma * noise(rng) + (unit(rng) < 0.5 ? kPi : 0.0);
        }
        d.length = std::max(0.1, o.length() + 0.05 * noise(rng));
        d.width = std::max(0.1, o.width() + 0.05 * noise(rng));
        d.robot_id = o.robot_id();
        f.detections.push_back(d);
      }
      if (m.clutter_per_frame > 0.0) {
        for (int c = clutter(rng); c > 0; --c) f.detections.push_back(Clutter(isn, m, rng));
      }
      std::shuffle(f.detections.begin(), f.detections.end(), rng);
      frames.push_back(std::move(f));
    }
  }
  std::sort(frames.begin(), frames.end(),
            [](const SimFrame& a, const SimFrame& b) { return a.arrival < b.arrival; });
  return frames;
}

// Feeds the frames in arrival order and calls on_eval(now, tracks) every eval_period seconds of
// arrival time, after AdvanceTo(now).
template <typename OnEval>
void Replay(Tracker& tracker, const std::vector<SimFrame>& frames, double t_end, OnEval&& on_eval,
            double eval_period = 0.1) {
  std::size_t next = 0;
  for (int k = 1; k * eval_period <= t_end + 1e-9; ++k) {
    const double now = k * eval_period;
    while (next < frames.size() && frames[next].arrival <= now) {
      const SimFrame& f = frames[next++];
      tracker.ProcessFrame(f.isn_id, f.stamp, f.detections);
    }
    tracker.AdvanceTo(now);
    on_eval(now, tracker.Tracks(now));
  }
}

// Index of the object nearest to the track, or -1 when none is within max_distance.
int NearestObject(const Track& track, const std::vector<SimObject>& objects, double t,
                  double max_distance = 0.5) {
  int best = -1;
  double best_d = max_distance;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const double d = (objects[o].At(t).position - track.state.head<2>()).norm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(o);
    }
  }
  return best;
}

bool AllFinite(const Track& t) {
  return t.state.allFinite() && t.covariance.allFinite() && t.velocity.allFinite() &&
         std::isfinite(t.body_heading);
}

double Rms(const std::vector<double>& v) {
  double sq = 0.0;
  for (double x : v) sq += x * x;
  return std::sqrt(sq / std::max<std::size_t>(1, v.size()));
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// --- The corridor: 3 ISNs, 4 people and a bed ---------------------------------------------------

struct CorridorFigures {
  int evaluations = 0;          // (object, time) pairs checked for "exactly one confirmed track"
  int overlap_evaluations = 0;  // ... of them while two ISNs saw the object
  int duplicates = 0;           // ... with two or more confirmed tracks
  int lost = 0;                 // ... with none
  int false_tracks = 0;         // confirmed tracks near no object (evaluation times)
  int identity_changes = 0;     // extra track ids an object had while in view
  int wrong_class = 0;  // confirmed tracks whose class is not the object's (evaluation times)
  int non_finite = 0;
  double speed_sq = 0.0, position_sq = 0.0, speed_max = 0.0;
  double speed_sq_person = 0.0, speed_sq_bed = 0.0;
  int error_samples = 0, person_samples = 0, bed_samples = 0;
  double latency_to_confirm_sum = 0.0;
  int confirmations = 0;
  std::vector<double> speed_errors;  // |error| of every sample

  double SpeedRms() const { return std::sqrt(speed_sq / std::max(1, error_samples)); }
  double PositionRms() const { return std::sqrt(position_sq / std::max(1, error_samples)); }
};

std::vector<SimObject> CorridorObjects(std::mt19937& rng) {
  std::uniform_real_distribution<double> speed(0.9, 1.5), start(-1.0, 1.0), phase(0.0, 4.0);
  std::vector<SimObject> objects;
  // People in lanes 0.6 m apart, in both directions, entering at the corridor's ends; the bed in
  // its own lane. All go straight through the three fields of view and out. People's speed
  // wanders within +-0.16 m/s of its start (accelerations of +-0.08 m/s^2 for 2-4 s).
  auto person = [&](double x, double y, double heading) {
    SimObject p(ObjectClass::kPerson, 0.5, 0.4, Vec2(x + start(rng), y), heading, speed(rng));
    p.Then(phase(rng), 0.0, 0.0);
    for (int k = 0; k < 5; ++k) p.Then(2.0, 0.08, 0.0).Then(4.0, -0.08, 0.0).Then(2.0, 0.08, 0.0);
    return p;
  };
  objects.push_back(person(-1.0, -1.1, 0.0));
  objects.push_back(person(21.0, -0.5, kPi));
  objects.push_back(person(-4.0, 0.1, 0.0));
  objects.push_back(person(37.0, -0.5, kPi));
  objects.emplace_back(ObjectClass::kBed, 2.2, 1.0, Vec2(-2.0 + start(rng), 0.9), 0.0, 0.7);
  return objects;
}

CorridorFigures RunCorridor(unsigned seed, const TrackerSettings& settings, double clutter) {
  std::mt19937 rng(seed);
  const std::vector<Isn> isns = CorridorIsns();
  const std::vector<SimObject> objects = CorridorObjects(rng);
  SensorModel sensors;
  sensors.clutter_per_frame = clutter;
  const double t_end = 34.0;
  const std::vector<SimFrame> frames = SimulateFrames(isns, objects, sensors, t_end, rng);
  Tracker tracker(settings);
  CorridorFigures fig;
  std::vector<char> confirmed_once(objects.size(), 0);
  std::vector<double> first_in_view(objects.size(), -1.0);
  std::vector<std::set<int>> ids(objects.size());
  Replay(tracker, frames, t_end, [&](double now, const std::vector<Track>& tracks) {
    std::vector<int> count(objects.size(), 0);
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (first_in_view[o] < 0.0 && SeenByAny(isns, objects[o].At(now).position)) {
        first_in_view[o] = now;
      }
    }
    for (const Track& t : tracks) {
      if (!AllFinite(t)) ++fig.non_finite;
      if (t.status == TrackStatus::kTentative) continue;
      const int o = NearestObject(t, objects, now);
      if (o < 0) {
        ++fig.false_tracks;
        continue;
      }
      const auto so = static_cast<std::size_t>(o);
      const SimObject& obj = objects[so];
      const TruthState truth = obj.At(now);
      const bool in_view = SeenByAny(isns, truth.position);
      if (!confirmed_once[so]) {
        confirmed_once[so] = 1;
        fig.latency_to_confirm_sum += now - first_in_view[so];
        ++fig.confirmations;
      }
      if (t.object_class != obj.object_class()) ++fig.wrong_class;
      if (!in_view) continue;
      ++count[so];
      ids[so].insert(t.id);
      if (now >= t.first_seen + 1.0) {
        const double e = t.state[kTrackSpeed] - truth.speed;
        fig.speed_sq += e * e;
        fig.speed_max = std::max(fig.speed_max, std::abs(e));
        fig.speed_errors.push_back(std::abs(e));
        fig.position_sq += (t.state.head<2>() - truth.position).squaredNorm();
        ++fig.error_samples;
        if (obj.object_class() == ObjectClass::kBed) {
          fig.speed_sq_bed += e * e;
          ++fig.bed_samples;
        } else {
          fig.speed_sq_person += e * e;
          ++fig.person_samples;
        }
      }
    }
    for (std::size_t o = 0; o < objects.size(); ++o) {
      if (!confirmed_once[o] || !SeenByAny(isns, objects[o].At(now).position)) continue;
      ++fig.evaluations;
      const Vec2 p = objects[o].At(now).position;
      if (std::count_if(isns.begin(), isns.end(), [&](const Isn& s) { return s.Sees(p); }) > 1) {
        ++fig.overlap_evaluations;
      }
      if (count[o] > 1) ++fig.duplicates;
      if (count[o] == 0) ++fig.lost;
    }
  });
  for (const auto& s : ids) fig.identity_changes += std::max(0, static_cast<int>(s.size()) - 1);
  return fig;
}

TEST(Tracker, ThreeOverlappingIsnsGiveOneTrackPerObjectAndPreciseSpeeds) {
  CorridorFigures all;
  double speed_sq_person = 0.0, speed_sq_bed = 0.0;
  int person_n = 0, bed_n = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const CorridorFigures f = RunCorridor(seed, TrackerSettings{}, 0.2);
    all.evaluations += f.evaluations;
    all.overlap_evaluations += f.overlap_evaluations;
    all.duplicates += f.duplicates;
    all.lost += f.lost;
    all.false_tracks += f.false_tracks;
    all.identity_changes += f.identity_changes;
    all.wrong_class += f.wrong_class;
    all.non_finite += f.non_finite;
    all.speed_sq += f.speed_sq;
    all.position_sq += f.position_sq;
    all.error_samples += f.error_samples;
    all.speed_max = std::max(all.speed_max, f.speed_max);
    all.speed_errors.insert(all.speed_errors.end(), f.speed_errors.begin(), f.speed_errors.end());
    all.latency_to_confirm_sum += f.latency_to_confirm_sum;
    all.confirmations += f.confirmations;
    speed_sq_person += f.speed_sq_person;
    speed_sq_bed += f.speed_sq_bed;
    person_n += f.person_samples;
    bed_n += f.bed_samples;
  }
  std::printf(
      "corridor, 6 seeds: %d checks (%d in overlaps), %d duplicate, %d lost, %d false, %d id "
      "changes, %d wrong "
      "class; RMS speed error %.4f m/s (people %.4f, bed %.4f), 95th percentile %.3f, 99th %.3f, "
      "max %.3f, RMS position error %.4f m over %d samples; mean time to confirm %.3f s\n",
      all.evaluations, all.overlap_evaluations, all.duplicates, all.lost, all.false_tracks,
      all.identity_changes, all.wrong_class, all.SpeedRms(),
      std::sqrt(speed_sq_person / std::max(1, person_n)),
      std::sqrt(speed_sq_bed / std::max(1, bed_n)), Quantile(all.speed_errors, 0.95),
      Quantile(all.speed_errors, 0.99), all.speed_max, all.PositionRms(), all.error_samples,
      all.latency_to_confirm_sum / std::max(1, all.confirmations));
  EXPECT_EQ(all.confirmations, 6 * 5);  // every object got a confirmed track
  EXPECT_GT(all.evaluations, 6 * 5 * 100);
  EXPECT_GT(all.overlap_evaluations, all.evaluations / 5);  // overlaps: 7 of the 21 m
  EXPECT_EQ(all.duplicates, 0);
  EXPECT_EQ(all.lost, 0);
  EXPECT_EQ(all.false_tracks, 0);
  EXPECT_EQ(all.identity_changes, 0);
  EXPECT_EQ(all.non_finite, 0);
  EXPECT_LT(all.SpeedRms(), 0.1);
  EXPECT_LT(all.PositionRms(), 0.05);
}

// --- A person walks, stops for 3 s, turns and walks off at 90 degrees ------------------------

struct StopTurnFigures {
  bool one_track = true;  // one confirmed track id for the person, no other confirmed track
  bool finite = true;
  std::vector<double> standing_speeds;   // from 1 s after the stop to the walk-off
  std::vector<double> heading_errors;    // from 2.5 s after the walk-off starts (1.5 s at speed)
  std::vector<double> transient_errors;  // 1.5 s to 2.5 s after it starts
  double speed_error_max_after = 0.0;    // from 2 s after the walk-off
};

StopTurnFigures RunStopTurn(unsigned seed) {
  std::mt19937 rng(seed);
  // Two ISNs overlapping by 4 m in a 20 m x 15 m room; the stop is in the overlap.
  const std::vector<Isn> isns = {{0, -5.0, 7.0, -5.0, 10.0, 0.0}, {1, 3.0, 15.0, -5.0, 10.0, 0.05}};
  // Walks +x at 1.2 m/s for 4 s, stops in 1 s (at t = 5), stands 3 s (turning on the spot to +y
  // in the middle of it), accelerates to 1.0 m/s along +y in 1 s (t = 8 to 9) and walks on.
  SimObject person(ObjectClass::kPerson, 0.5, 0.4, Vec2(0.0, 0.0), 0.0, 1.2);
  person.Then(4.0, 0.0, 0.0).Then(1.0, -1.2, 0.0);
  person.Then(1.25, 0.0, 0.0).Then(0.5, 0.0, kPi).Then(1.25, 0.0, 0.0);
  person.Then(1.0, 1.0, 0.0).Then(4.0, 0.0, 0.0);
  const std::vector<SimObject> objects = {person};
  const double t_end = 13.0;
  const std::vector<SimFrame> frames = SimulateFrames(isns, objects, SensorModel{}, t_end, rng);
  Tracker tracker;
  StopTurnFigures fig;
  std::set<int> ids;
  Replay(tracker, frames, t_end, [&](double now, const std::vector<Track>& tracks) {
    const TruthState truth = objects[0].At(now);
    int near = 0;
    for (const Track& t : tracks) {
      fig.finite = fig.finite && AllFinite(t);
      if (t.status == TrackStatus::kTentative) continue;
      if (NearestObject(t, objects, now) != 0) {
        fig.one_track = false;
        continue;
      }
      ++near;
      ids.insert(t.id);
      const double speed = t.state[kTrackSpeed];
      const double heading_error = std::abs(Wrap(t.state[kTrackHeading] - kPi / 2));
      if (now >= 6.0 && now <= 8.0) fig.standing_speeds.push_back(speed);
      if (now >= 9.5 && now < 10.5) fig.transient_errors.push_back(heading_error);
      if (now >= 10.5) fig.heading_errors.push_back(heading_error);
      if (now >= 10.0) {
        fig.speed_error_max_after =
            std::max(fig.speed_error_max_after, std::abs(speed - truth.speed));
      }
    }
    if (!ids.empty() && near != 1) fig.one_track = false;
  });
  fig.one_track = fig.one_track && ids.size() == 1 && fig.standing_speeds.size() > 15;
  return fig;
}

TEST(Tracker, FollowsAPersonWhoStopsAndWalksOffAtNinetyDegrees) {
  std::vector<double> standing, heading, transient;
  double speed_max = 0.0;
  int one_track = 0;
  const int seeds = 20;
  for (unsigned seed = 1; seed <= seeds; ++seed) {
    const StopTurnFigures f = RunStopTurn(seed);
    EXPECT_TRUE(f.finite) << "seed " << seed;
    EXPECT_TRUE(f.one_track) << "seed " << seed;
    one_track += f.one_track ? 1 : 0;
    standing.insert(standing.end(), f.standing_speeds.begin(), f.standing_speeds.end());
    heading.insert(heading.end(), f.heading_errors.begin(), f.heading_errors.end());
    transient.insert(transient.end(), f.transient_errors.begin(), f.transient_errors.end());
    speed_max = std::max(speed_max, f.speed_error_max_after);
  }
  double standing_mean = 0.0;
  for (double v : standing) standing_mean += v / static_cast<double>(standing.size());
  std::printf(
      "stop and turn, %d seeds: one track in %d; standing speed mean %.3f m/s, 95th percentile "
      "%.3f, max %.3f; heading error 1.5-2.5 s after the walk-off RMS %.3f rad, from 2.5 s RMS "
      "%.3f max %.3f; speed error from 2 s max %.3f m/s\n",
      seeds, one_track, standing_mean, Quantile(standing, 0.95), Quantile(standing, 1.0),
      Rms(transient), Rms(heading), Quantile(heading, 1.0), speed_max);
  // At 3 cm noise the speed of a standing person reads ~0.04 m/s (the norm of a noisy zero).
  EXPECT_LT(standing_mean, 0.06);
  EXPECT_LT(Quantile(standing, 0.95), 0.1);
  EXPECT_LT(Quantile(standing, 1.0), 0.3);
  // Converged: the steady-state heading noise at 1 m/s is ~0.05 rad (velocity noise / speed).
  EXPECT_LT(Rms(transient), 0.15);
  EXPECT_LT(Rms(heading), 0.08);
  EXPECT_LT(Quantile(heading, 1.0), 0.25);
  EXPECT_LT(speed_max, 0.2);
}

TEST(Tracker, ExactlyRepeatedDetectionsOfAStandingObjectStayFinite) {
  // No noise at all: the velocity converges to exactly zero, where the heading is atan2(0, 0).
  Tracker tracker;
  Detection d;
  d.object_class = ObjectClass::kBed;
  d.position = Vec2(3.0, 4.0);
  d.heading = 0.7;
  d.length = 2.2;
  d.width = 1.0;
  for (int k = 0; k < 1000; ++k) {
    tracker.ProcessFrame(0, 0.1 * k, std::span<const Detection>(&d, 1));
  }
  const std::vector<Track> tracks = tracker.Tracks(100.0);
  ASSERT_EQ(tracks.size(), 1u);
  const Track& t = tracks[0];
  EXPECT_TRUE(AllFinite(t));
  EXPECT_EQ(t.status, TrackStatus::kConfirmed);
  EXPECT_LT(t.state[kTrackSpeed], 1e-6);
  EXPECT_NEAR(t.state[kTrackHeading], 0.7, 1e-9);  // held: the body orientation
  EXPECT_NEAR(t.body_heading, 0.7, 1e-9);
  EXPECT_NEAR(t.covariance(kTrackHeading, kTrackHeading), kPi * kPi / 3, 1e-12);  // unobservable
  const std::vector<controller::Obstacle> obstacles = tracker.ToObstacles(100.0);
  ASSERT_EQ(obstacles.size(), 1u);
  EXPECT_EQ(obstacles[0].turn_rate, 0.0);  // below motion_heading_min_speed
  EXPECT_NEAR(obstacles[0].pose.heading, 0.7, 1e-9);
}

// --- Two people pass each other 0.6 m apart ---------------------------------------------------

TEST(Tracker, PeoplePassingCloselyKeepTheirTracks) {
  const int runs = 100;
  int swaps = 0, other_failures = 0;
  for (unsigned seed = 1; seed <= runs; ++seed) {
    std::mt19937 rng(1000 + seed);
    std::uniform_real_distribution<double> meet(4.0, 16.0), speed(1.0, 1.5);
    const double xm = meet(rng), sa = speed(rng), sb = speed(rng);
    const double t_meet = 8.0 / sa;
    // A walks +x at y = -0.3, B walks -x at y = +0.3; they are abreast at x = xm at t_meet.
    const std::vector<SimObject> objects = {
        SimObject(ObjectClass::kPerson, 0.5, 0.4, Vec2(xm - 8.0, -0.3), 0.0, sa),
        SimObject(ObjectClass::kPerson, 0.5, 0.4, Vec2(xm + sb * t_meet, 0.3), kPi, sb)};
    const double t_end = t_meet + 2.5;
    const std::vector<SimFrame> frames =
        SimulateFrames(CorridorIsns(), objects, SensorModel{}, t_end, rng);
    Tracker tracker;
    std::array<int, 2> before{-1, -1}, after{-1, -1};
    Replay(tracker, frames, t_end, [&](double now, const std::vector<Track>& tracks) {
      const bool at_before = std::abs(now - (t_meet - 2.0)) < 0.05;
      const bool at_after = std::abs(now - (t_meet + 2.0)) < 0.05;
      if (!at_before && !at_after) return;
      for (const Track& t : tracks) {
        if (t.status == TrackStatus::kTentative) continue;
        const int o = NearestObject(t, objects, now);
        if (o >= 0) (at_before ? before : after)[static_cast<std::size_t>(o)] = t.id;
      }
    });
    if (before[0] < 0 || before[1] < 0 || after[0] < 0 || after[1] < 0) {
      ++other_failures;
    } else if (before[0] == after[1] || before[1] == after[0]) {
      ++swaps;
    } else if (before != after) {
      ++other_failures;
    }
  }
  std::printf("passing at 0.6 m, %d runs: %d swaps, %d other identity failures\n", runs, swaps,
              other_failures);
  EXPECT_LE(swaps + other_failures, 2);  // kept in at least 98 of 100 (measured: docs/tracker.md)
}

// --- Lifecycle: leaving the fields of view, clutter ---------------------------------------------

TEST(Tracker, ATrackIsDeletedTheDocumentedTimeAfterItsObjectLeaves) {
  std::mt19937 rng(7);
  // Walks +x out of the corridor's far end (ISN 2 sees up to x = 20.5) at about t = 4.6 s.
  const std::vector<SimObject> objects = {
      SimObject(ObjectClass::kPerson, 0.5, 0.4, Vec2(15.0, 0.0), 0.0, 1.2)};
  const double t_end = 8.0;
  const std::vector<SimFrame> frames =
      SimulateFrames(CorridorIsns(), objects, SensorModel{}, t_end, rng);
  const TrackerSettings settings;
  Tracker tracker(settings);
  int id = -1;
  double last_update = -1.0;
  std::vector<std::pair<double, bool>> present;  // (now, the track is reported)
  bool coasted = false;
  Replay(
      tracker, frames, t_end,
      [&](double now, const std::vector<Track>& tracks) {
        bool found = false;
        for (const Track& t : tracks) {
          if (t.status == TrackStatus::kTentative) continue;
          if (id < 0) id = t.id;
          if (t.id != id) continue;
          found = true;
          last_update = t.last_update;
          coasted = coasted || t.status == TrackStatus::kCoasting;
        }
        present.emplace_back(now, found);
      },
      0.02);
  ASSERT_GE(id, 0);
  EXPECT_NEAR(last_update, 4.6, 0.15);
  EXPECT_TRUE(coasted);
  for (const auto& [now, found] : present) {
    if (now > 1.0 && now <= last_update + settings.confirmed_max_unseen - 1e-9) {
      EXPECT_TRUE(found) << "t = " << now << ", last update " << last_update;
    }
    if (now > last_update + settings.confirmed_max_unseen + 1e-9) {
      EXPECT_FALSE(found) << "t = " << now << ", last update " << last_update;
    }
  }
  EXPECT_EQ(tracker.num_tracks(), 0);  // removed, not only hidden
  EXPECT_EQ(tracker.stats().tracks_deleted, tracker.stats().tracks_born);
}

TEST(Tracker, ClutterAloneConfirmsNoTrack) {
  long born = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(seed);
    SensorModel sensors;
    sensors.clutter_per_frame = 2.0;  // per ISN frame, uniform over its 9.5 m x 3 m
    const std::vector<SimFrame> frames = SimulateFrames(CorridorIsns(), {}, sensors, 30.0, rng);
    Tracker tracker;
    int confirmed_seen = 0;
    Replay(tracker, frames, 30.0, [&](double, const std::vector<Track>& tracks) {
      for (const Track& t : tracks) confirmed_seen += t.status != TrackStatus::kTentative;
    });
    EXPECT_EQ(confirmed_seen, 0) << "seed " << seed;
    EXPECT_EQ(tracker.stats().tracks_confirmed, 0) << "seed " << seed;
    EXPECT_GT(tracker.stats().tracks_born, 1000) << "seed " << seed;
    born += tracker.stats().tracks_born;
  }
  std::printf("clutter 2 per frame per ISN, 5 x 30 s: %ld tentative tracks born, none confirmed\n",
              born);
}

// --- Robots, obstacles, ordering -------------------------------------------------------------

TEST(Tracker, IdentifiedRobotsGoToTheirOwnTrack) {
  std::mt19937 rng(3);
  // Robot 7 (a bed) and a person walking beside it, 0.8 m apart centre to centre.
  const std::vector<SimObject> objects = {
      SimObject(ObjectClass::kBed, 2.2, 1.0, Vec2(1.0, 0.4), 0.0, 0.8, 7),
      SimObject(ObjectClass::kPerson, 0.5, 0.4, Vec2(1.0, -0.4), 0.0, 0.8)};
  const double t_end = 10.0;
  SensorModel sensors;
  sensors.misclassification = 0.0;
  const std::vector<SimFrame> frames = SimulateFrames(CorridorIsns(), objects, sensors, t_end, rng);
  Tracker tracker;
  std::set<int> robot_track_ids, person_track_ids;
  bool robot_confirmed_at_once = true;
  Replay(tracker, frames, t_end, [&](double now, const std::vector<Track>& tracks) {
    for (const Track& t : tracks) {
      const int o = NearestObject(t, objects, now);
      if (o == 0) {
        EXPECT_EQ(t.robot_id, 7);
        robot_track_ids.insert(t.id);
        robot_confirmed_at_once = robot_confirmed_at_once && t.status != TrackStatus::kTentative;
      } else if (o == 1 && t.status != TrackStatus::kTentative) {
        EXPECT_EQ(t.robot_id, -1);
        person_track_ids.insert(t.id);
      }
    }
    if (now > 1.0) {
      const auto all = tracker.ToObstacles(now);
      const auto without = tracker.ToObstacles(now, RobotTracks::kExclude);
      EXPECT_EQ(all.size(), 2u) << now;
      ASSERT_EQ(without.size(), 1u) << now;
      EXPECT_EQ(without[0].id, *person_track_ids.begin());
    }
  });
  EXPECT_EQ(robot_track_ids.size(), 1u);
  EXPECT_EQ(person_track_ids.size(), 1u);
  EXPECT_TRUE(robot_confirmed_at_once);

  // The robot reappears 3 m away (relocalised): its track restarts there and keeps its id.
  Detection d;
  d.object_class = ObjectClass::kBed;
  d.position = Vec2(20.0, 0.0);  // it was near x = 9
  d.length = 2.2;
  d.width = 1.0;
  d.robot_id = 7;
  tracker.ProcessFrame(0, 10.2, std::span<const Detection>(&d, 1));
  tracker.AdvanceTo(10.3);
  bool found = false;
  for (const Track& t : tracker.Tracks(10.3)) {
    if (t.robot_id != 7) continue;
    found = true;
    EXPECT_EQ(t.id, *robot_track_ids.begin());
    EXPECT_NEAR(t.state[kTrackX], 20.0, 1e-6);
  }
  EXPECT_TRUE(found);
}

TEST(Tracker, ObstaclesCarryTheBoxVelocityAndTurnRateTheMpcPredictsWith) {
  std::mt19937 rng(11);
  // A bed on a circle: 0.7 m/s, turning at 0.1 rad/s, in one ISN's 20 m x 20 m view.
  SimObject bed(ObjectClass::kBed, 2.2, 1.0, Vec2(0.0, -5.0), 0.0, 0.7);
  bed.Then(30.0, 0.0, 0.1);
  const std::vector<SimObject> objects = {bed};
  const std::vector<Isn> isns = {{0, -10.0, 10.0, -10.0, 10.0, 0.0}};
  const double t_end = 12.0;
  const std::vector<SimFrame> frames = SimulateFrames(isns, objects, SensorModel{}, t_end, rng);
  Tracker tracker;
  Replay(tracker, frames, t_end, [](double, const std::vector<Track>&) {});
  const std::vector<controller::Obstacle> obstacles = tracker.ToObstacles(t_end);
  ASSERT_EQ(obstacles.size(), 1u);
  const controller::Obstacle& o = obstacles[0];
  const TruthState truth = bed.At(t_end);
  EXPECT_NEAR(o.pose.x, truth.position.x(), 0.05);
  EXPECT_NEAR(o.pose.y, truth.position.y(), 0.05);
  EXPECT_NEAR(Wrap(o.pose.heading - truth.heading), 0.0, 0.05);  // body, pointing forward
  // Velocity noise is ~0.03 m/s and turn-rate noise ~0.02 rad/s here (docs/tracker.md).
  EXPECT_NEAR((o.velocity - 0.7 * Vec2(std::cos(truth.heading), std::sin(truth.heading))).norm(),
              0.0, 0.1);
  EXPECT_NEAR(o.turn_rate, 0.1, 0.06);
  const Vec2 extent = o.shape.vertex(0) - o.shape.vertex(2);  // diagonal of the box
  EXPECT_NEAR(extent.norm(), std::hypot(2.2, 1.0), 0.1);
  // The MPC's CVTR prediction of this obstacle 3 s ahead lands where the bed will be, within what
  // those errors allow: 3 s * 0.03 m/s + 0.5 * 0.7 m/s * 0.02 rad/s * (3 s)^2 = 0.15 m (1 sigma).
  const controller::Pose2 ahead = controller::PredictPose(o, 3.0);
  const TruthState later = bed.At(t_end + 3.0);
  EXPECT_NEAR(std::hypot(ahead.x - later.position.x(), ahead.y - later.position.y()), 0.0, 0.4);
  EXPECT_NEAR(Wrap(ahead.heading - later.heading), 0.0, 0.2);
  // Exactly the CVTR closed form: the 2 s prediction is the circle through the track's state.
  const double w = o.turn_rate, h = std::atan2(o.velocity.y(), o.velocity.x());
  const double v = o.velocity.norm();
  const controller::Pose2 two = controller::PredictPose(o, 2.0);
  EXPECT_NEAR(two.x, o.pose.x + v / w * (std::sin(h + 2.0 * w) - std::sin(h)), 1e-9);
  EXPECT_NEAR(two.y, o.pose.y - v / w * (std::cos(h + 2.0 * w) - std::cos(h)), 1e-9);

  // A person's box heading is meaningless: the obstacle is a square along the motion.
  Tracker people;
  Detection d;
  d.object_class = ObjectClass::kPerson;
  d.length = 0.5;
  d.width = 0.3;
  for (int k = 0; k < 30; ++k) {
    d.position = Vec2(1.2 * 0.1 * k, 0.0);
    d.heading = 1.3 * k;  // random-looking
    people.ProcessFrame(0, 0.1 * k, std::span<const Detection>(&d, 1));
  }
  const auto square = people.ToObstacles(2.9);
  ASSERT_EQ(square.size(), 1u);
  EXPECT_NEAR(square[0].pose.heading, 0.0, 0.05);
  EXPECT_NEAR((square[0].shape.vertex(0) - square[0].shape.vertex(1)).norm(), 0.5, 0.05);
  EXPECT_NEAR((square[0].shape.vertex(1) - square[0].shape.vertex(2)).norm(), 0.5, 0.05);
}

TEST(Tracker, ReorderBufferAppliesFramesInStampOrder) {
  // The corridor with the ISNs' 20-50 ms latency: with the default 60 ms window no frame is late;
  // with no window, the frames that arrive after a newer one are dropped (and say so).
  std::mt19937 rng(5);
  const std::vector<SimObject> objects = CorridorObjects(rng);
  const std::vector<SimFrame> frames =
      SimulateFrames(CorridorIsns(), objects, SensorModel{}, 20.0, rng);
  Tracker buffered;
  TrackerSettings immediate_settings;
  immediate_settings.reorder_window = 0.0;
  Tracker immediate(immediate_settings);
  long late = 0;
  for (const SimFrame& f : frames) {
    EXPECT_EQ(buffered.ProcessFrame(f.isn_id, f.stamp, f.detections), FrameStatus::kAccepted);
    late += immediate.ProcessFrame(f.isn_id, f.stamp, f.detections) == FrameStatus::kDroppedLate;
  }
  buffered.AdvanceTo(21.0);
  EXPECT_EQ(buffered.stats().frames_dropped_late, 0);
  EXPECT_EQ(buffered.stats().frames_applied, static_cast<long>(frames.size()));
  EXPECT_EQ(immediate.stats().frames_dropped_late, late);
  EXPECT_GT(late, static_cast<long>(frames.size()) / 50);  // ~5 % arrive after a newer one
  // A frame older than the last applied one (about 20.0 s now) is late; a newer one is not.
  Detection d;
  EXPECT_EQ(buffered.ProcessFrame(0, 19.9, std::span<const Detection>(&d, 1)),
            FrameStatus::kDroppedLate);
  EXPECT_EQ(buffered.ProcessFrame(0, 20.5, std::span<const Detection>(&d, 1)),
            FrameStatus::kAccepted);
  EXPECT_EQ(buffered.stats().frames_dropped_late, 1);
}

// --- Bad input ---------------------------------------------------------------------------------

std::string FrameError(Tracker& tracker, int isn, double stamp, const std::vector<Detection>& d) {
  try {
    tracker.ProcessFrame(isn, stamp, d);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Tracker, BadInputThrowsNamingTheIsnAndTheDetection) {
  Tracker tracker;
  std::vector<Detection> d(3);
  for (int i = 0; i < 3; ++i) d[static_cast<std::size_t>(i)].position = Vec2(i, 0.0);
  EXPECT_EQ(FrameError(tracker, 4, 1.0, d), "");

  std::vector<Detection> bad = d;
  bad[1].position.x() = std::nan("");
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("ISN 4, detection 1: position (nan"),
            std::string::npos)
      << FrameError(tracker, 4, 1.1, bad);
  bad = d;
  bad[2].position_covariance << 0.01, 0.0, 0.0, -0.01;
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("ISN 4, detection 2: position_covariance"),
            std::string::npos);
  bad = d;
  bad[2].position_covariance << 0.01, 0.02, 0.02, 0.01;  // symmetric, indefinite
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("not symmetric positive definite"),
            std::string::npos);
  bad = d;
  bad[0].position_covariance << 0.01, 0.001, 0.0, 0.01;  // not symmetric
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("detection 0"), std::string::npos);
  bad = d;
  bad[0].heading = std::numeric_limits<double>::infinity();
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("detection 0: heading inf"), std::string::npos);
  bad = d;
  bad[1].width = 0.0;
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("detection 1: box"), std::string::npos);
  bad = d;
  bad[1].object_class = static_cast<ObjectClass>(9);
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("object_class 9"), std::string::npos);
  bad = d;
  bad[0].robot_id = 2;
  bad[2].robot_id = 2;
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("detection 2: robot_id 2 was already given"),
            std::string::npos);
  bad = d;
  bad[0].robot_id = -3;
  EXPECT_NE(FrameError(tracker, 4, 1.1, bad).find("robot_id -3"), std::string::npos);
  EXPECT_EQ(FrameError(tracker, 5, std::nan(""), d), "ISN 5: frame stamp nan is not finite");
  EXPECT_THROW(tracker.AdvanceTo(std::numeric_limits<double>::infinity()), std::invalid_argument);
  // Nothing of the frames that threw was used.
  tracker.AdvanceTo(1.2);
  EXPECT_EQ(tracker.stats().frames_applied, 1);
  EXPECT_EQ(tracker.num_tracks(), 3);
}

TEST(TrackerSettings, DefaultsAreValidAndABadValueIsNamed) {
  EXPECT_NO_THROW(TrackerSettings{}.Validate());
  auto message = [](const TrackerSettings& s) -> std::string {
    try {
      s.Validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  TrackerSettings s;
  s.gate_chi2 = -1.0;
  EXPECT_EQ(message(s), "TrackerSettings.gate_chi2 = -1 is out of range: expected (0, 100]");
  s = TrackerSettings{};
  s.person.maneuver_accel_psd = 0.001;  // below the quiet level
  EXPECT_NE(message(s).find("TrackerSettings.person.maneuver_accel_psd = 0.001"),
            std::string::npos);
  s = TrackerSettings{};
  s.coast_after = 5.0;
  EXPECT_NE(message(s).find("TrackerSettings.coast_after = 5"), std::string::npos);
  s = TrackerSettings{};
  s.confirm_hits = 0;
  EXPECT_NE(message(s).find("TrackerSettings.confirm_hits = 0"), std::string::npos);
  s = TrackerSettings{};
  s.reorder_window = std::nan("");
  EXPECT_THROW(Tracker{s}, std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::map
