#include "wardfleet/fleet/allocation.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/map/assignment.hpp"

namespace wardfleet::fleet {

using controller::RequireIn;

namespace {

double TravelOrThrow(const std::optional<double>& t, const std::string& robot_id,
                     const std::string& place) {
  if (t && (!std::isfinite(*t) || *t < 0.0)) {
    throw std::invalid_argument("travel time " + std::to_string(*t) + " s for robot '" + robot_id +
                                "' to '" + place + "' (expected finite and >= 0)");
  }
  return t.value_or(-1.0);
}

// How near a robot came to being fit for a job: the deferral reports the nearest over all robots.
int Nearness(Unfit u) {
  switch (u) {
    case Unfit::kNone:
      return 5;
    case Unfit::kNotYet:
      return 4;
    case Unfit::kBattery:
      return 3;
    case Unfit::kUnreachable:
      return 2;
    default:
      return 1;
  }
}

// Every pair assessed once, jobs and robots in the order the method considers them.
struct Problem {
  std::vector<const Job*> jobs;
  std::vector<const IdleRobot*> robots;
  std::vector<std::vector<Fitness>> fit;  // [job][robot]
  double deferred_completion = 1.0;       // s from now
};

Problem Prepare(double now, std::span<const Job> jobs, std::span<const IdleRobot> robots,
                const map::Facility& facility, const TravelTimeFn& travel,
                const AllocationSettings& settings, bool by_priority) {
  settings.Validate();
  if (!std::isfinite(now)) throw std::invalid_argument("allocation time is not finite");
  Problem p;
  std::set<std::string> ids;
  for (const Job& job : jobs) {
    if (job.state != JobState::kQueued) {
      throw std::invalid_argument("job '" + job.id() + "' is " + ToString(job.state) +
                                  ", not queued: it cannot be allocated");
    }
    if (!ids.insert(job.id()).second) {
      throw std::invalid_argument("job '" + job.id() + "' is given twice to the allocation");
    }
    p.jobs.push_back(&job);
  }
  ids.clear();
  for (const IdleRobot& robot : robots) {
    if (!ids.insert(robot.id).second) {
      throw std::invalid_argument("robot '" + robot.id + "' is given twice to the allocation");
    }
    if (!(robot.state_of_charge >= 0.0 && robot.state_of_charge <= 1.0)) {
      throw std::invalid_argument("robot '" + robot.id + "': state of charge " +
                                  std::to_string(robot.state_of_charge) + " (expected [0, 1])");
    }
    p.robots.push_back(&robot);
  }
  std::sort(p.jobs.begin(), p.jobs.end(), [by_priority](const Job* a, const Job* b) {
    if (by_priority && a->request.priority != b->request.priority) {
      return a->request.priority > b->request.priority;
    }
    if (a->submitted_at != b->submitted_at) return a->submitted_at < b->submitted_at;
    return a->id() < b->id();
  });
  std::sort(p.robots.begin(), p.robots.end(),
            [](const IdleRobot* a, const IdleRobot* b) { return a->id < b->id; });
  double longest = 0.0;
  for (const Job* job : p.jobs) {
    auto& row = p.fit.emplace_back();
    for (const IdleRobot* robot : p.robots) {
      row.push_back(Assess(TimeAt(now), *job, *robot, facility, travel, settings));
      if (row.back().unfit == Unfit::kNone) {
        longest = std::max(longest, Seconds(row.back().estimate.completion) - now);
      }
    }
  }
  p.deferred_completion = 2.0 * longest + 1.0;
  return p;
}

// The result for `robot_of[i]` (index into p.robots, -1: deferred) for each job i.
AllocationResult Finish(const Problem& p, const std::vector<int>& robot_of, double now,
                        const AllocationSettings& settings) {
  AllocationResult result;
  result.deferred_completion = p.deferred_completion;
  for (std::size_t i = 0; i < p.jobs.size(); ++i) {
    const Job& job = *p.jobs[i];
    const double w = settings.Weight(job.request.priority);
    if (robot_of[i] >= 0) {
      const auto r = static_cast<std::size_t>(robot_of[i]);
      const JobEstimate& e = p.fit[i][r].estimate;
      result.assignments.push_back({job.id(), p.robots[r]->id, e});
      result.weighted_completion += w * (Seconds(e.completion) - now);
      continue;
    }
    Unfit reason = Unfit::kWrongKind;
    for (const Fitness& f : p.fit[i]) {
      if (Nearness(f.unfit) > Nearness(reason)) reason = f.unfit;
    }
    if (reason == Unfit::kNone) {
      reason = Unfit::kRobotsTaken;
      result.deferred_cost += w * p.deferred_completion;
    }
    result.deferred.push_back({job.id(), reason});
  }
  return result;
}

}  // namespace

const char* ToString(Unfit reason) {
  switch (reason) {
    case Unfit::kNone:
      return "fit";
    case Unfit::kWrongKind:
      return "wrong_kind";
    case Unfit::kUnreachable:
      return "unreachable";
    case Unfit::kBattery:
      return "battery";
    case Unfit::kNotYet:
      return "not_yet";
    case Unfit::kRobotsTaken:
      return "robots_taken";
  }
  return "?";
}

double EnergyModel::Consumption(double travel_time, double dwell_time) const {
  return per_metre * mean_speed * travel_time + per_second * (travel_time + dwell_time);
}

void EnergyModel::Validate() const {
  RequireIn("EnergyModel", "per_metre", per_metre, 0.0, 1.0);
  RequireIn("EnergyModel", "per_second", per_second, 0.0, 1.0);
  RequireIn("EnergyModel", "reserve", reserve, 0.0, 1.0, false, true);
  RequireIn("EnergyModel", "mean_speed", mean_speed, 0.0, 3.0, true);
}

double AllocationSettings::Weight(Priority priority) const {
  switch (priority) {
    case Priority::kStat:
      return weight_stat;
    case Priority::kUrgent:
      return weight_urgent;
    case Priority::kRoutine:
      break;
  }
  return weight_routine;
}

void AllocationSettings::Validate() const {
  constexpr double kBig = 1e6;
  RequireIn("AllocationSettings", "weight_routine", weight_routine, 0.0, kBig, true);
  RequireIn("AllocationSettings", "weight_urgent", weight_urgent, weight_routine, kBig);
  RequireIn("AllocationSettings", "weight_stat", weight_stat, weight_urgent, kBig);
  RequireIn("AllocationSettings", "pickup_dwell", pickup_dwell, 0.0, kBig);
  RequireIn("AllocationSettings", "dropoff_dwell", dropoff_dwell, 0.0, kBig);
  RequireIn("AllocationSettings", "max_early_wait", max_early_wait, 0.0, kBig);
  energy.Validate();
}

Fitness Assess(Time at, const Job& job, const IdleRobot& robot, const map::Facility& facility,
               const TravelTimeFn& travel, const AllocationSettings& settings) {
  const double now = Seconds(at);
  const map::Place& pickup = map::RequirePlace(facility, job.request.pickup);
  map::RequirePlace(facility, job.request.dropoff);
  Fitness f;
  if (robot.kind != ServingRobotKind(job.request.kind)) {
    f.unfit = Unfit::kWrongKind;
    return f;
  }
  const double t1 = TravelOrThrow(travel(robot.id, robot.pose, pickup.name), robot.id, pickup.name);
  const double t2 = t1 < 0.0 ? -1.0
                             : TravelOrThrow(travel(robot.id, pickup.pose, job.request.dropoff),
                                             robot.id, job.request.dropoff);
  if (t1 < 0.0 || t2 < 0.0) {
    f.unfit = Unfit::kUnreachable;
    return f;
  }
  JobEstimate& e = f.estimate;
  e.to_pickup = t1;
  e.wait_for_start = std::max(0.0, Seconds(job.request.earliest_start.value_or(at)) - (now + t1));
  e.pickup_to_dropoff = t2;
  const double dwell = settings.pickup_dwell + settings.dropoff_dwell;
  e.completion = TimeAt(now + t1 + e.wait_for_start + t2 + dwell);
  e.energy = settings.energy.Consumption(t1 + t2, e.wait_for_start + dwell);
  if (robot.state_of_charge - e.energy < settings.energy.reserve) {
    f.unfit = Unfit::kBattery;
  } else if (e.wait_for_start > settings.max_early_wait) {
    f.unfit = Unfit::kNotYet;
  }
  return f;
}

AllocationResult Allocate(Time at, std::span<const Job> jobs, std::span<const IdleRobot> robots,
                          const map::Facility& facility, const TravelTimeFn& travel,
                          const AllocationSettings& settings) {
  const double now = Seconds(at);
  const Problem p = Prepare(now, jobs, robots, facility, travel, settings, /*by_priority=*/true);
  const auto n = static_cast<Eigen::Index>(p.jobs.size());
  const auto m = static_cast<Eigen::Index>(p.robots.size());
  // Rows: jobs. Columns: the robots, then one "not now" column per job (its own only). Costs in
  // units of 1 ms of weighted completion time, rounded, so that allocations equal to 1 ms tie
  // exactly; the tie-breaking term adds less than half a unit in all.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(n, m + n, kInf);
  const double epsilon = 0.25 / (static_cast<double>(m) * static_cast<double>(n * n) + 1.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = settings.Weight(p.jobs[static_cast<std::size_t>(i)]->request.priority);
    for (Eigen::Index r = 0; r < m; ++r) {
      const Fitness& f = p.fit[static_cast<std::size_t>(i)][static_cast<std::size_t>(r)];
      if (f.unfit != Unfit::kNone) continue;
      cost(i, r) = std::round(w * (Seconds(f.estimate.completion) - now) * 1000.0) +
                   epsilon * static_cast<double>(r * (n - i));
    }
    cost(i, m + i) = std::round(w * p.deferred_completion * 1000.0);
  }
  const map::AssignmentResult solved = map::SolveAssignment(cost);
  std::vector<int> robot_of(p.jobs.size(), -1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int col = solved.row_to_col[static_cast<std::size_t>(i)];
    if (col >= 0 && col < m) robot_of[static_cast<std::size_t>(i)] = col;
  }
  return Finish(p, robot_of, now, settings);
}

AllocationResult AllocateGreedy(Time at, std::span<const Job> jobs,
                                std::span<const IdleRobot> robots, const map::Facility& facility,
                                const TravelTimeFn& travel, const AllocationSettings& settings) {
  const double now = Seconds(at);
  const Problem p = Prepare(now, jobs, robots, facility, travel, settings, /*by_priority=*/false);
  std::vector<int> robot_of(p.jobs.size(), -1);
  std::vector<bool> taken(p.robots.size(), false);
  for (std::size_t i = 0; i < p.jobs.size(); ++i) {
    for (std::size_t r = 0; r < p.robots.size(); ++r) {
      if (taken[r] || p.fit[i][r].unfit != Unfit::kNone) continue;
      // Robots are in id order: a strictly nearer one replaces, an equal one does not.
      if (robot_of[i] < 0 ||
          p.fit[i][r].estimate.to_pickup <
              p.fit[i][static_cast<std::size_t>(robot_of[i])].estimate.to_pickup) {
        robot_of[i] = static_cast<int>(r);
      }
    }
    if (robot_of[i] >= 0) taken[static_cast<std::size_t>(robot_of[i])] = true;
  }
  return Finish(p, robot_of, now, settings);
}

}  // namespace wardfleet::fleet
