#pragma once
// The figures of a scenario run (figures/src/figures.cpp): the panels of the paper's Fig. 6 and
// 7, and Fig. 8's comparison of several runs. Drawn with plot.hpp (cairo) from the runs' results.

#include <filesystem>
#include <vector>

#include "wardfleet/runs/runner.hpp"

namespace wardfleet::figures {

using runs::RunResult;

/// The run's figure (Fig. 6/7 panels), lettered by the figure: (a) trajectory with footprints,
/// obstacles and walls, (b) heading, (c) wheel speeds, (d) wheel accelerations, (e) steering
/// angles, (f) wheel speed difference, (g) lateral deviation and the candidate in use. PNG.
void WriteRunFigure(const RunResult& run, const std::filesystem::path& path);

/// Fig. 8: several runs of one scenario overlaid (motion, speed difference, heading). PNG.
void WriteComparisonFigure(const std::vector<const RunResult*>& runs,
                           const std::filesystem::path& path);

}  // namespace wardfleet::figures
