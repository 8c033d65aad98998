#include "wardfleet/runs/report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace wardfleet::runs {

nlohmann::json Finite(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

namespace {

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(Finite(v[i]));
  return a;
}

nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) rows.push_back(VectorJson(m.row(i).transpose()));
  return rows;
}

}  // namespace

nlohmann::json SummaryJson(const RunSummary& s) {
  nlohmann::json j;
  j["scenario"] = s.scenario;
  j["variant"] = controller::ToString(s.variant);
  j["collision"] = s.collision;
  j["collision_time"] = s.collision_time ? nlohmann::json(std::round(*s.collision_time * 1e3) / 1e3)
                                         : nlohmann::json();
  j["min_clearance_obstacles"] = Finite(s.min_clearance_obstacles);
  j["min_clearance_walls"] = Finite(s.min_clearance_walls);
  j["lateral_rms"] = s.lateral_rms;
  j["lateral_max"] = s.lateral_max;
  j["max_speed_difference"] = s.max_speed_difference;
  j["max_linearised_speed_difference"] = s.max_linearised_speed_difference;
  j["limits_held"] = s.limits_held;
  j["limit_violations"] = s.limit_violations;
  j["reached_end"] = s.reached_end;
  j["time_to_end"] = std::round(s.time_to_end * 1e3) / 1e3;  // whole steps: no float noise
  j["steps"] = s.steps;
  j["fallback_steps"] = s.fallback_steps;
  j["step_time_us"] = {
      {"median", s.step_time_us.median}, {"p99", s.step_time_us.p99}, {"max", s.step_time_us.max}};
  return j;
}

void WriteCsv(const RunResult& run, const std::filesystem::path& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path.string());
  out << "t,X,Y,theta,v_f,v_r,a_f,a_r,delta_f,delta_r,speed_difference,"
         "linearised_speed_difference";
  for (const ObstacleSpec& o : run.scenario.obstacles) out << ",dist_" << o.name;
  for (std::size_t i = 0; i < run.scenario.walls.size(); ++i) out << ",dist_wall" << i;
  out << ",lateral_error,progress,compute_time_us,status,candidates,chosen_shift,qp_iterations\n";
  char buf[64];
  auto num = [&](double v) {
    if (std::isnan(v)) return std::string();
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  for (const StepLog& s : run.steps) {
    out << num(s.t);
    for (int i = 0; i < controller::kNumStates; ++i) out << ',' << num(s.state[i]);
    for (int i = 0; i < controller::kNumInputs; ++i) out << ',' << num(s.input[i]);
    out << ',' << num(s.speed_difference) << ',' << num(s.linearised_speed_difference);
    for (double d : s.obstacle_distances) out << ',' << num(d);
    for (double d : s.wall_distances) out << ',' << num(d);
    out << ',' << num(s.lateral_error) << ',' << num(s.progress) << ',' << num(s.compute_time_us)
        << ',' << controller::ToString(s.status) << ',' << s.num_candidates << ','
        << num(s.chosen_shift) << ',' << s.qp_iterations << '\n';
  }
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

QpDumper::QpDumper(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw std::runtime_error("cannot create the QP dump directory " + dir_.string() +
                             (ec ? ": " + ec.message() : ""));
  }
}

QpDumper::~QpDumper() {
  try {
    Flush();
  } catch (...) {
    // A destructor must not throw; Flush() is called explicitly where errors matter.
  }
}

void QpDumper::BeginStep(int step, double t) {
  Flush();
  step_ = step;
  t_ = t;
}

void QpDumper::OnQp(const controller::QpRecord& r) {
  nlohmann::json q;
  q["label"] = r.label;
  q["num_variables"] = r.hessian->rows();
  q["num_rows"] = r.constraint_matrix->rows();
  q["H"] = MatrixJson(*r.hessian);
  q["g"] = VectorJson(*r.gradient);
  q["A"] = MatrixJson(*r.constraint_matrix);
  q["lbA"] = VectorJson(*r.constraint_lower);
  q["ubA"] = VectorJson(*r.constraint_upper);
  q["lb"] = VectorJson(*r.variable_lower);
  q["ub"] = VectorJson(*r.variable_upper);
  q["x"] = VectorJson(*r.solution);
  q["status"] = controller::ToString(r.info.status);
  q["iterations"] = r.info.iterations;
  q["active_constraints"] = r.info.active_constraints;
  q["objective"] = Finite(r.info.objective);
  qps_.push_back(std::move(q));
}

void QpDumper::Flush() {
  if (step_ < 0) return;
  char name[32];
  std::snprintf(name, sizeof name, "step_%05d.json", step_);
  const std::filesystem::path path = dir_ / name;
  std::ofstream out(path);
  nlohmann::json j;
  j["format"] = "wardfleet-qp-dump/1";
  j["step"] = step_;
  j["t"] = t_;
  j["qps"] = std::move(qps_);
  out << j.dump() << '\n';  // not DumpJson: full precision, to solve the same QP again
  if (!out) throw std::runtime_error("cannot write " + path.string());
  qps_ = nlohmann::json::array();
  step_ = -1;
  ++files_;
}

}  // namespace wardfleet::runs
