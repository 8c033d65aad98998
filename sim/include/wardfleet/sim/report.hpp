#pragma once
// What a scenario run writes for people: the per-step CSV, the summary as JSON, the figures of the
// paper's Fig. 6-8 panels, and the QP dump of `scenario run --dump-qp` (docs/qp-dump-format.md).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/sim/runner.hpp"

namespace wardfleet::sim {

/// The summary of paper-scenarios.md as one JSON object (the interface of `scenario run --json`).
nlohmann::json SummaryJson(const RunSummary& summary);

/// v as JSON, or null when it is not finite (JSON has no infinity: "nothing to measure").
nlohmann::json Finite(double v);

/// One row per controller step: t, X, Y, theta, v_f, v_r, a_f, a_r, delta_f, delta_r,
/// speed_difference, linearised_speed_difference, dist_<obstacle> for each obstacle,
/// dist_wall<i> for each wall, lateral_error, progress, compute_time_us, status, candidates,
/// chosen_shift, qp_iterations. Throws std::runtime_error naming the path when it cannot write.
void WriteCsv(const RunResult& run, const std::filesystem::path& path);

/// The run's figure (Fig. 6/7 panels), lettered by the figure: (a) trajectory with footprints,
/// obstacles and walls, (b) heading, (c) wheel speeds, (d) wheel accelerations, (e) steering
/// angles, (f) wheel speed difference, (g) lateral deviation and the candidate in use. PNG.
void WriteRunFigure(const RunResult& run, const std::filesystem::path& path);

/// Fig. 8: several runs of one scenario overlaid (motion, speed difference, heading). PNG.
void WriteComparisonFigure(const std::vector<const RunResult*>& runs,
                           const std::filesystem::path& path);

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

}  // namespace wardfleet::sim
