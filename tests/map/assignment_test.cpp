#include "wardfleet/map/assignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace wardfleet::map {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The reference: every partial assignment of rows to distinct allowed columns, the best being the
// one with the most pairs and, among those, the least cost.
struct Best {
  int pairs = -1;
  double cost = 0.0;
};

void Enumerate(const Eigen::MatrixXd& c, int row, std::vector<char>& col_used, int pairs,
               double cost, Best& best) {
  if (row == c.rows()) {
    if (pairs > best.pairs || (pairs == best.pairs && cost < best.cost)) best = {pairs, cost};
    return;
  }
  Enumerate(c, row + 1, col_used, pairs, cost, best);  // row left unassigned
  for (int j = 0; j < c.cols(); ++j) {
    if (col_used[static_cast<std::size_t>(j)] || !std::isfinite(c(row, j))) continue;
    col_used[static_cast<std::size_t>(j)] = 1;
    Enumerate(c, row + 1, col_used, pairs + 1, cost + c(row, j), best);
    col_used[static_cast<std::size_t>(j)] = 0;
  }
}

Best BruteForce(const Eigen::MatrixXd& c) {
  Best best;
  std::vector<char> used(static_cast<std::size_t>(c.cols()), 0);
  Enumerate(c, 0, used, 0, 0.0, best);
  return best;
}

// The result must be a consistent assignment of allowed pairs whose reported cost is its cost.
void ExpectConsistent(const Eigen::MatrixXd& c, const AssignmentResult& r) {
  ASSERT_EQ(r.row_to_col.size(), static_cast<std::size_t>(c.rows()));
  ASSERT_EQ(r.col_to_row.size(), static_cast<std::size_t>(c.cols()));
  int pairs = 0;
  double cost = 0.0;
  for (int i = 0; i < c.rows(); ++i) {
    const int j = r.row_to_col[static_cast<std::size_t>(i)];
    if (j < 0) continue;
    ASSERT_LT(j, c.cols());
    EXPECT_TRUE(std::isfinite(c(i, j))) << "forbidden pair (" << i << ", " << j << ") used";
    EXPECT_EQ(r.col_to_row[static_cast<std::size_t>(j)], i);
    ++pairs;
    cost += c(i, j);
  }
  for (int j = 0; j < c.cols(); ++j) {
    const int i = r.col_to_row[static_cast<std::size_t>(j)];
    if (i >= 0) {
      EXPECT_EQ(r.row_to_col[static_cast<std::size_t>(i)], j);
    }
  }
  EXPECT_EQ(r.num_assigned, pairs);
  EXPECT_NEAR(r.cost, cost, 1e-9);
}

TEST(SolveAssignment, MatchesBruteForceOnRandomMatricesWithForbiddenPairs) {
  std::mt19937 rng(20240611);
  std::uniform_int_distribution<int> size(0, 6);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0, with_forbidden = 0, rectangular = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int rows = size(rng), cols = size(rng);
    // A third of the trials with small integer costs (many ties), the rest real, some negative.
    const bool integer = trial % 3 == 0;
    const double p_forbidden = (trial % 5) * 0.15;  // 0, 15, 30, 45, 60 %
    Eigen::MatrixXd c(rows, cols);
    bool any_forbidden = false;
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) {
        if (unit(rng) < p_forbidden) {
          c(i, j) = kInf;
          any_forbidden = true;
        } else {
          c(i, j) = integer ? std::floor(unit(rng) * 4.0) : 20.0 * unit(rng) - 5.0;
        }
      }
    }
    const AssignmentResult r = SolveAssignment(c);
    ExpectConsistent(c, r);
    const Best best = BruteForce(c);
    ASSERT_EQ(r.num_assigned, best.pairs) << "trial " << trial << "\n" << c;
    ASSERT_NEAR(r.cost, best.cost, 1e-9) << "trial " << trial << "\n" << c;
    ++checked;
    with_forbidden += any_forbidden ? 1 : 0;
    rectangular += rows != cols ? 1 : 0;
  }
  EXPECT_EQ(checked, 3000);
  EXPECT_GT(with_forbidden, 1000);
  EXPECT_GT(rectangular, 2000);
}

TEST(SolveAssignment, PrefersMorePairsOverLowerCost) {
  // Row 0 alone would take column 0 (cost 0), but then row 1 (allowed only in column 0) stays out:
  // two pairs at cost 100 + 50 beat one pair at cost 0.
  Eigen::MatrixXd c(2, 2);
  c << 0.0, 100.0, 50.0, kInf;
  const AssignmentResult r = SolveAssignment(c);
  EXPECT_EQ(r.num_assigned, 2);
  EXPECT_EQ(r.row_to_col[0], 1);
  EXPECT_EQ(r.row_to_col[1], 0);
  EXPECT_DOUBLE_EQ(r.cost, 150.0);
}

TEST(SolveAssignment, EmptyAndAllForbidden) {
  EXPECT_EQ(SolveAssignment(Eigen::MatrixXd(0, 3)).col_to_row.size(), 3u);
  EXPECT_EQ(SolveAssignment(Eigen::MatrixXd(4, 0)).row_to_col.size(), 4u);
  const AssignmentResult r = SolveAssignment(Eigen::MatrixXd::Constant(3, 2, kInf));
  EXPECT_EQ(r.num_assigned, 0);
  for (int j : r.row_to_col) EXPECT_EQ(j, -1);
  for (int i : r.col_to_row) EXPECT_EQ(i, -1);
}

TEST(SolveAssignment, LargeCostsKeepTheirOrder) {
  // Costs far from zero: the shift and the penalty must not lose the difference.
  Eigen::MatrixXd c(3, 3);
  c << 1e9 + 1, 1e9 + 2, 1e9 + 3, 1e9 + 2, 1e9 + 4, 1e9 + 6, 1e9 + 3, 1e9 + 6, kInf;
  const AssignmentResult r = SolveAssignment(c);
  const Best best = BruteForce(c);
  EXPECT_EQ(r.num_assigned, 3);
  EXPECT_NEAR(r.cost, best.cost, 1e-3);
}

TEST(SolveAssignment, NanOrMinusInfinityIsNamed) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(2, 3);
  c(1, 2) = std::nan("");
  try {
    SolveAssignment(c);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cost(1, 2) = nan"), std::string::npos) << e.what();
  }
  c(1, 2) = -kInf;
  EXPECT_THROW(SolveAssignment(c), std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::map
