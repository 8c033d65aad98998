#include "wardfleet/fleet/fleet.hpp"

#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>

#include "overloaded.hpp"

namespace wardfleet::fleet {

void FleetSettings::Validate() const {
  coordinator.Validate();
  jobs.Validate();
  if (!(deadlock_time > 0.0) || !std::isfinite(deadlock_time)) {
    throw std::invalid_argument("FleetSettings: deadlock_time = " + std::to_string(deadlock_time) +
                                " is not a positive number of seconds");
  }
}

Fleet::Fleet(const map::Facility& facility, const map::WorldMap& world, JobStore* store,
             FleetSettings settings)
    : facility_(facility),
      world_(world),
      store_(store),
      s_((settings.Validate(), std::move(settings))),
      coordinator_(world_, s_.coordinator),
      travel_times_(world_, s_.coordinator.planner, s_.coordinator.speed),
      standstills_(s_.deadlock_time),
      jobs_running_(!s_.recover_first || store == nullptr) {
  TravelTimeFn travel = [this](const std::string& robot, const controller::Pose2& from,
                               const std::string& place) -> std::optional<double> {
    const auto it = job_robot_kinds_.find(robot);
    if (it == job_robot_kinds_.end()) return std::nullopt;
    return travel_times_.Estimate(it->second, from, place);
  };
  manager_ =
      std::make_unique<JobManager>(facility_, coordinator_, store, std::move(travel), s_.jobs);
  if (!jobs_running_) manager_->HoldJobsUntilRecover();
}

Fleet::~Fleet() = default;

void Fleet::AddJobRobot(const std::string& id, const RobotModel& model, const std::string& home) {
  manager_->AddRobot(id, model, home);
  job_robot_kinds_[id] = model.kind;
}

void Fleet::AddGoToRobot(const std::string& id, const RobotModel& model) {
  manager_->AddGoToRobot(id, model);
}

void Fleet::AddRobot(const std::string& id, const RobotModel& model) {
  if (manager_->robots().count(id) > 0) {
    throw std::invalid_argument("robot '" + id + "' is added twice");
  }
  coordinator_.AddRobot(id, model);
}

bool Fleet::RemoveRobot(const std::string& id) {
  if (manager_->robots().count(id) > 0) return false;  // the lifecycle keeps its robots
  return coordinator_.RemoveRobot(id);
}

void Fleet::Warm() {
  if (facility_.places.size() < 2) return;
  for (RobotKind kind : {RobotKind::kBed, RobotKind::kCart}) {
    const std::string id = std::string("__warm_up_") + ToString(kind);
    coordinator_.AddRobot(id, RobotModel::Of(kind));
    coordinator_.SendTo(id, facility_.places[0].pose, facility_.places[1].pose);
    coordinator_.RemoveRobot(id);
    if (store_ != nullptr) {
      travel_times_.Estimate(kind, facility_.places[0].pose, facility_.places[1].name);
    }
  }
}

ActionResult Fleet::Apply(const FleetAction& action, Time now) {
  ActionResult result;
  JobManager& lifecycle = *manager_;
  try {
    std::visit(
        Overloaded{
            [&](const SubmitJob& a) {
              const JobStore::SubmitResult r = lifecycle.Submit(a.request, now);
              result.job = r.job;
              result.created = r.created;
            },
            [&](const CancelJob& a) { result.job = lifecycle.Cancel(a.job_id, a.actor, now); },
            [&](const ConfirmJob& a) { result.job = lifecycle.Confirm(a.job_id, a.actor, now); },
            [&](const PauseRobot& a) { lifecycle.Pause(a.robot_id, now); },
            [&](const ResumeRobot& a) { lifecycle.Resume(a.robot_id, now); },
            [&](const StopRobots& a) { result.robots = lifecycle.EmergencyStop(a.zone, now); },
            [&](const ReleaseRobots&) { result.robots = lifecycle.ReleaseEmergency(now); },
            [&](const RemovedFromFloor& a) { lifecycle.Removed(a.robot_id, a.actor, now); },
            [&](const GoToPlace& a) { lifecycle.GoTo(a.robot_id, a.place, now); },
            [&](const GoTo& a) {
              if (manager_->robots().count(a.robot_id) > 0) {
                throw std::invalid_argument("robot '" + a.robot_id +
                                            "' is the lifecycle's: send it to a place (GoToPlace)");
              }
              result.route = coordinator_.SendTo(a.robot_id, a.from, a.goal, a.ends);
            },
        },
        action);
  } catch (const JobStoreError& e) {
    result.outcome = ActionResult::Outcome::kStoreFailed;
    result.error = e.what();
  } catch (const std::invalid_argument& e) {
    result.outcome = ActionResult::Outcome::kRefused;
    result.error = e.what();
  }
  return result;
}

void Fleet::Begin(const StepInput& in) {
  now_ = in.now;
  out_ = StepOutput{};
  out_.now = in.now;
  for (const FleetAction& a : in.actions) out_.results.push_back(Apply(a, in.now));

  reports_.clear();
  observations_.clear();
  for (const RobotInput& r : in.robots) {
    if (manager_->robots().count(r.id) > 0) {
      reports_.push_back(RobotReport{r.id, r.pose, r.speed, r.state_of_charge, r.fault});
    }
    observations_.push_back(RobotObservation{r.id, r.state, r.previous_input});
  }
  // The lifecycle's cycle, before the coordinator's: its sends and stops take effect now. Until
  // the recovering step (recover_first) the robots that take jobs are held.
  try {
    manager_->Update(in.now, reports_);
    if (!jobs_running_ && in.recover) {
      out_.recovered = manager_->Recover(in.now);
      jobs_running_ = true;
    }
  } catch (const std::exception& e) {
    out_.jobs_error = e.what();
  }
  out_.unknown = manager_->unknown_reports();
  coordinator_.BeginCycle(in.now, observations_, in.seen);
}

std::size_t Fleet::num_solves() const { return coordinator_.num_solves(); }

void Fleet::SolveOne(std::size_t k) { coordinator_.SolveOne(k); }

const StepOutput& Fleet::End() {
  out_.commands = coordinator_.EndCycle();
  for (const std::string& id : coordinator_.unknown_ids()) out_.unknown.push_back(id);
  out_.events = manager_->TakeEvents();
  // The deadlock measure, on the poses the lifecycle was given.
  std::map<std::string, controller::Pose2> poses;
  std::set<std::string> offline;
  for (const auto& [id, m] : manager_->robots()) {
    poses[id] = m.pose;
    if (m.mode() == RobotMode::kOffline) offline.insert(id);
  }
  out_.standstills = standstills_.Update(now_, *manager_, coordinator_, poses, offline);
  return out_;
}

const StepOutput& Fleet::Step(const StepInput& input) {
  Begin(input);
  for (std::size_t k = 0; k < num_solves(); ++k) SolveOne(k);
  return End();
}

}  // namespace wardfleet::fleet
