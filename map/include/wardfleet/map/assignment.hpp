#pragma once
// Optimal assignment of rows to columns (linear sum assignment) with forbidden pairs: the solver
// the tracker uses to assign detections to tracks (docs/tracker.md).
//
// Method: the shortest-augmenting-path form of the Hungarian method with row and column
// potentials (Jonker and Volgenant, Computing 38, 1987, augmentation phase; O(n^2 m) for n rows
// and m >= n columns). Forbidden pairs are replaced by one finite penalty larger than the cost of
// any assignment without them, so the optimum first uses as few forbidden pairs as possible and
// those are then left out of the result.

#include <Eigen/Core>
#include <vector>

namespace wardfleet::map {

struct AssignmentResult {
  /// For each row, the column it is assigned to, or -1 (no allowed column was left for it).
  std::vector<int> row_to_col;
  /// For each column, the row assigned to it, or -1.
  std::vector<int> col_to_row;
  int num_assigned = 0;  ///< number of assigned (allowed) pairs
  double cost = 0.0;     ///< sum of the costs of the assigned pairs
};

/// Solves the rectangular assignment problem on `cost` (rows x columns; either may be larger or
/// zero). An entry of +infinity forbids the pair. The result has the largest possible number of
/// allowed pairs, each row and each column used at most once, and among those the least total cost.
/// Throws std::invalid_argument naming the entry when an entry is NaN or -infinity.
AssignmentResult SolveAssignment(const Eigen::MatrixXd& cost);

}  // namespace wardfleet::map
