#include "wardfleet/runs/free_run.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "temp_store.hpp"
#include "wardfleet/controller/model.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/runs/ward_sim.hpp"

namespace wardfleet::runs {

namespace {

constexpr double kTs = 0.1;    // s, the coordinator's cycle (as the run's)
constexpr int kSubsteps = 10;  // plant steps per cycle (as the run's)

bool Driving(fleet::JobState s) {
  return s == fleet::JobState::kToPickup || s == fleet::JobState::kToDropoff;
}

// One robot of one kind alone on the floor, doing jobs one after another.
class Alone {
 public:
  Alone(const map::Facility& facility, const map::WorldMap& world,
        const fleet::FleetSettings& settings, fleet::RobotKind kind)
      : store_(store_file_.path()),
        fleet_(facility, world, &store_, settings),
        model_(fleet::RobotModel::Of(kind)) {
    fleet_.AddJobRobot(kId, model_, Homes(facility, 1).front());
  }

  std::optional<FreeRunTime> Drive(const FreeRunJob& job, double cap) {
    const fleet::Actor staff{fleet::ActorKind::kStaff, "free run"};
    FreeRunTime out;
    fleet::JobState state = fleet::JobState::kQueued;
    const double start = t_;
    for (bool first = true; t_ - start < cap; first = false) {
      fleet::StepInput in;
      in.now = fleet::TimeAt(t_);
      if (first) {
        // The legs alone, with no time window: the job may go at once.
        fleet::JobRequest request = job.request;
        request.earliest_start.reset();
        request.deadline.reset();
        in.actions.push_back(fleet::SubmitJob{std::move(request)});
      }
      if (state == fleet::JobState::kAtPickup || state == fleet::JobState::kAtDropoff) {
        in.actions.push_back(fleet::ConfirmJob{job.request.id, staff});
      }
      // It stands where the fleet's robot set off until it sets off itself.
      if (first || state == fleet::JobState::kQueued || state == fleet::JobState::kAssigned) {
        x_ << job.set_off.x, job.set_off.y, job.set_off.heading, 0.0, 0.0;
        u_.setZero();
      }
      in.robots.push_back(fleet::RobotInput{.id = kId,
                                            .pose = {x_[0], x_[1], x_[2]},
                                            .speed = std::max(std::abs(x_[3]), std::abs(x_[4])),
                                            .state_of_charge = 1.0,
                                            .fault = false,
                                            .state = x_,
                                            .previous_input = u_});
      const fleet::StepOutput& step = fleet_.Step(in);
      for (const fleet::ActionResult& r : step.results) {
        if (!r.ok()) throw std::runtime_error("free run of " + job.request.id + ": " + r.error);
      }
      const fleet::JobState before = state;
      state = fleet_.jobs()->jobs().at(job.request.id).state;
      if (Driving(state) && state != before) {
        const planner::Trajectory* route = fleet_.coordinator().Reference(kId);
        if (route != nullptr) out.route += route->duration();
      }
      if (fleet::IsFinal(state)) {
        if (state != fleet::JobState::kCompleted) return std::nullopt;
        return out;
      }
      if (Driving(state)) out.driving += kTs;
      if (!step.commands.empty()) u_ = step.commands.front().input;
      for (int k = 0; k < kSubsteps; ++k) {
        x_ = controller::IntegrateRk4(model_.geometry, x_, u_, kTs / kSubsteps, 1);
      }
      t_ += kTs;
    }
    return std::nullopt;
  }

 private:
  static constexpr const char* kId = "free_run";
  TempStore store_file_;
  fleet::JobStore store_;
  fleet::Fleet fleet_;
  fleet::RobotModel model_;
  controller::State x_ = controller::State::Zero();
  controller::Input u_ = controller::Input::Zero();
  double t_ = 0.0;
};

}  // namespace

std::map<std::string, FreeRunTime> FreeRuns(const map::Facility& facility,
                                            const map::WorldMap& world,
                                            const fleet::FleetSettings& settings,
                                            std::span<const FreeRunJob> jobs, double cap) {
  std::map<std::string, FreeRunTime> out;
  std::map<fleet::RobotKind, std::unique_ptr<Alone>> alone;
  for (const FreeRunJob& job : jobs) {
    std::unique_ptr<Alone>& a = alone[job.kind];
    if (!a) a = std::make_unique<Alone>(facility, world, settings, job.kind);
    if (std::optional<FreeRunTime> t = a->Drive(job, cap)) {
      out[job.request.id] = *t;
    } else {
      a.reset();  // the job is still open there: the kind's next job gets a fleet of its own
    }
  }
  return out;
}

}  // namespace wardfleet::runs
