#include "wardfleet/map/assignment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace wardfleet::map {

namespace {

// Minimum-cost perfect assignment of the n rows of `a` (n <= m, all entries finite) to distinct
// columns. Shortest augmenting paths from one new row at a time (Dijkstra on reduced costs
// a(i, j) - u(i) - v(j) >= 0), 1-based with column 0 as the virtual start of each path.
// Returns row_to_col (0-based).
std::vector<int> AssignDense(const Eigen::MatrixXd& a) {
  const int n = static_cast<int>(a.rows()), m = static_cast<int>(a.cols());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(static_cast<std::size_t>(n) + 1, 0.0),
      v(static_cast<std::size_t>(m) + 1, 0.0);
  std::vector<int> p(static_cast<std::size_t>(m) + 1, 0);    // row matched to column j (0: none)
  std::vector<int> way(static_cast<std::size_t>(m) + 1, 0);  // previous column on the path
  std::vector<double> minv(static_cast<std::size_t>(m) + 1);
  std::vector<char> used(static_cast<std::size_t>(m) + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[static_cast<std::size_t>(j0)] = 1;
      const int i0 = p[static_cast<std::size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        const auto sj = static_cast<std::size_t>(j);
        if (used[sj]) continue;
        const double reduced = a(i0 - 1, j - 1) - u[static_cast<std::size_t>(i0)] - v[sj];
        if (reduced < minv[sj]) {
          minv[sj] = reduced;
          way[sj] = j0;
        }
        if (minv[sj] < delta) {
          delta = minv[sj];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        const auto sj = static_cast<std::size_t>(j);
        if (used[sj]) {
          u[static_cast<std::size_t>(p[sj])] += delta;
          v[sj] -= delta;
        } else {
          minv[sj] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<std::size_t>(j0)] != 0);
    // Flip the matched and unmatched edges along the path back to the virtual column 0.
    do {
      const int j1 = way[static_cast<std::size_t>(j0)];
      p[static_cast<std::size_t>(j0)] = p[static_cast<std::size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(static_cast<std::size_t>(n), -1);
  for (int j = 1; j <= m; ++j) {
    const int i = p[static_cast<std::size_t>(j)];
    if (i != 0) row_to_col[static_cast<std::size_t>(i - 1)] = j - 1;
  }
  return row_to_col;
}

}  // namespace

AssignmentResult SolveAssignment(const Eigen::MatrixXd& cost) {
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double c = cost(i, j);
      if (std::isnan(c) || c == -std::numeric_limits<double>::infinity()) {
        std::ostringstream os;
        os << "SolveAssignment: cost(" << i << ", " << j << ") = " << c
           << " is not allowed (finite, or +inf for a forbidden pair)";
        throw std::invalid_argument(os.str());
      }
      if (std::isfinite(c)) {
        lo = std::min(lo, c);
        hi = std::max(hi, c);
      }
    }
  }
  AssignmentResult result;
  result.row_to_col.assign(static_cast<std::size_t>(rows), -1);
  result.col_to_row.assign(static_cast<std::size_t>(cols), -1);
  if (rows == 0 || cols == 0 || lo > hi) return result;  // nothing, or every pair forbidden

  // Costs shifted to [0, range]; a forbidden pair costs more than any n allowed pairs together, so
  // one forbidden pair fewer always wins (n = the smaller dimension, the number of pairs used).
  const bool transpose = rows > cols;
  const int n = transpose ? cols : rows;
  const double range = hi - lo;
  const double penalty = (range + 1.0) * (n + 1);
  Eigen::MatrixXd a(n, transpose ? rows : cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double c = cost(i, j);
      const double shifted = std::isfinite(c) ? c - lo : penalty;
      if (transpose) {
        a(j, i) = shifted;
      } else {
        a(i, j) = shifted;
      }
    }
  }
  const std::vector<int> matched = AssignDense(a);
  for (int k = 0; k < n; ++k) {
    const int other = matched[static_cast<std::size_t>(k)];
    const int i = transpose ? other : k, j = transpose ? k : other;
    if (other < 0 || !std::isfinite(cost(i, j))) continue;
    result.row_to_col[static_cast<std::size_t>(i)] = j;
    result.col_to_row[static_cast<std::size_t>(j)] = i;
    ++result.num_assigned;
    result.cost += cost(i, j);
  }
  return result;
}

}  // namespace wardfleet::map
