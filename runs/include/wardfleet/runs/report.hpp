#pragma once
// What a scenario run writes for people: the per-step CSV, the summary as JSON, and the QP dump
// of `scenario run --dump-qp` (docs/qp-dump-format.md). The figures are figures/figures.hpp.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/runs/runner.hpp"

namespace wardfleet::runs {

/// The summary of paper-scenarios.md as one JSON object (the interface of `scenario run --json`).
nlohmann::json SummaryJson(const RunSummary& summary);

/// v as JSON, or null when it is not finite (JSON has no infinity: "nothing to measure").
nlohmann::json Finite(double v);

/// One row per controller step: t, X, Y, theta, v_f, v_r, a_f, a_r, delta_f, delta_r,
/// speed_difference, linearised_speed_difference, dist_<obstacle> for each obstacle,
/// dist_wall<i> for each wall, lateral_error, progress, compute_time_us, status, candidates,
/// chosen_shift, qp_iterations. Throws std::runtime_error naming the path when it cannot write.
void WriteCsv(const RunResult& run, const std::filesystem::path& path);

/// Writes every QP a run solves as DIR/step_NNNNN.json (docs/qp-dump-format.md).
class QpDumper : public controller::QpObserver {
 public:
  /// Creates the directory; throws std::runtime_error naming it when that fails.
  explicit QpDumper(std::filesystem::path dir);
  ~QpDumper() override;
  /// Starts a new step: flushes the previous step's file.
  void BeginStep(int step, double t);
  void OnQp(const controller::QpRecord& record) override;
  /// Writes the last step's file.
  void Flush();
  int files_written() const { return files_; }

 private:
  std::filesystem::path dir_;
  int step_ = -1;
  double t_ = 0.0;
  nlohmann::json qps_ = nlohmann::json::array();
  int files_ = 0;
};

}  // namespace wardfleet::runs
