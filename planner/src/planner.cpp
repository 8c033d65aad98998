#include "wardfleet/planner/planner.hpp"

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/OptimizationObjective.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/prm/ConnectionStrategy.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <queue>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::planner {

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

constexpr double kPi = std::numbers::pi;

// To [-pi, pi), OMPL's SO2 interval (controller::WrapAngle gives (-pi, pi]).
double Wrap(double a) {
  const double r = controller::WrapAngle(a);
  return r >= kPi ? -kPi : r;
}

std::string FmtPose(const Pose2& p) {
  return "(" + controller::FormatFixed(p.x, 2) + ", " + controller::FormatFixed(p.y, 2) + ", " +
         controller::FormatFixed(p.heading * 180.0 / kPi, 1) + " deg)";
}

Pose2 ToPose(const ob::State* s) {
  const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  return {se2->getX(), se2->getY(), se2->getYaw()};
}

void FromPose(const Pose2& p, ob::State* s) {
  auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  se2->setXY(p.x, p.y);
  se2->setYaw(Wrap(p.heading));
}

Pose2 Interpolate(const Pose2& a, const Pose2& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
          Wrap(a.heading + t * Wrap(b.heading - a.heading))};
}

}  // namespace

Footprint Footprint::Of(controller::RobotKind kind) {
  const controller::RobotSpec& spec = controller::Spec(kind);
  return {spec.geometry.length, spec.geometry.width, spec.head_first, spec.geometry.l_f,
          spec.geometry.l_r};
}

void SeedOmpl(std::uint32_t seed) { ompl::RNG::setSeed(seed); }

const char* ToString(RouteStatus status) {
  switch (status) {
    case RouteStatus::kOk:
      return "ok";
    case RouteStatus::kInvalidStart:
      return "invalid_start";
    case RouteStatus::kInvalidGoal:
      return "invalid_goal";
    case RouteStatus::kNoRoute:
      return "no_route";
    case RouteStatus::kTimeout:
      return "timeout";
  }
  return "unknown";
}

void PlannerSettings::Validate() const {
  const auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("PlannerSettings.") + name +
                                  " must be positive and finite, got " + std::to_string(v));
    }
  };
  const auto non_negative = [](const char* name, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("PlannerSettings.") + name +
                                  " must be non-negative and finite, got " + std::to_string(v));
    }
  };
  non_negative("margin", margin);
  positive("check_spacing", check_spacing);
  positive("preferred_clearance", preferred_clearance);
  non_negative("clearance_weight", clearance_weight);
  non_negative("heading_weight", heading_weight);
  non_negative("rotation_weight", rotation_weight);
  positive("lattice_spacing", lattice_spacing);
  positive("max_edge", max_edge);
  if (lattice_headings < 1 || lattice_headings > 64) {
    throw std::invalid_argument("PlannerSettings.lattice_headings must be in [1, 64], got " +
                                std::to_string(lattice_headings));
  }
  if (neighbours < 1) {
    throw std::invalid_argument("PlannerSettings.neighbours must be at least 1, got " +
                                std::to_string(neighbours));
  }
  if (!(search_weight >= 1.0 && search_weight <= 5.0)) {
    throw std::invalid_argument("PlannerSettings.search_weight must be in [1, 5], got " +
                                std::to_string(search_weight));
  }
  if (!(start_recovery >= 0.0 && start_recovery <= 1.0)) {
    throw std::invalid_argument("PlannerSettings.start_recovery must be in [0, 1] m, got " +
                                std::to_string(start_recovery));
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("PlannerSettings.max_iterations must be at least 1, got " +
                                std::to_string(max_iterations));
  }
  if (simplify_passes < 0) {
    throw std::invalid_argument("PlannerSettings.simplify_passes must be non-negative, got " +
                                std::to_string(simplify_passes));
  }
}

std::vector<Pose2> Densify(const std::vector<Pose2>& poses, double spacing, double turn_radius) {
  std::vector<Pose2> out;
  if (poses.empty()) return out;
  out.push_back(poses.front());
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Pose2& a = poses[i - 1];
    const Pose2& b = poses[i];
    const double move =
        std::hypot(b.x - a.x, b.y - a.y) + turn_radius * std::abs(Wrap(b.heading - a.heading));
    const int steps = std::max(1, static_cast<int>(std::ceil(move / spacing)));
    for (int k = 1; k <= steps; ++k)
      out.push_back(Interpolate(a, b, static_cast<double>(k) / steps));
  }
  return out;
}

double PathLength(const std::vector<Pose2>& poses) {
  double length = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    length += std::hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
  }
  return length;
}

// ------------------------------------------------------------------------------------------------

namespace {

// A coarse 2D grid of where the footprint's reference point may possibly be (a necessary
// condition: the inscribed disc of radius width/2 keeps the margin), used to tell "no route" from
// "not found" and to guide the roadmap search along the shortest corridor path.
class CoarseReach {
 public:
  static constexpr double kCell = 0.2;  // m

  void Build(const map::DistanceGrid& grid, double needed) {
    origin_ = grid.origin();
    nx_ = static_cast<int>(std::ceil(grid.size_x() * grid.resolution() / kCell));
    ny_ = static_cast<int>(std::ceil(grid.size_y() * grid.resolution() / kCell));
    free_.assign(static_cast<std::size_t>(nx_) * ny_, 0);
    const double half_diagonal = kCell / std::numbers::sqrt2;
    for (int iy = 0; iy < ny_; ++iy) {
      for (int ix = 0; ix < nx_; ++ix) {
        // The distance field is 1-Lipschitz: no point of the cell can do better than this.
        free_[Index(ix, iy)] = grid.Distance(Centre(ix, iy)) + half_diagonal >= needed ? 1 : 0;
      }
    }
  }

  // Distances (m, 8-connected over the free cells) from every cell to the goal's cell, by
  // Dijkstra from the goal; the shortest path to the goal from any cell descends them. The goal's
  // and the start's cells count as free (their poses were checked exactly).
  void ComputeField(const Vec2& goal, const Vec2& start) {
    field_.assign(free_.size(), kUnreached);
    const int g = CellIndex(goal), s = CellIndex(start);
    if (g < 0 || s < 0) return;
    using Entry = std::pair<float, int>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
    field_[g] = 0.0f;
    open.push({0.0f, g});
    while (!open.empty()) {
      const auto [d, i] = open.top();
      open.pop();
      if (d > field_[i]) continue;
      const int ix = i % nx_, iy = i / nx_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int jx = ix + dx, jy = iy + dy;
          if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
          const int j = Index(jx, jy);
          if (!free_[j] && j != s) continue;
          const float step =
              static_cast<float>(kCell * ((dx != 0 && dy != 0) ? std::numbers::sqrt2 : 1.0));
          if (d + step < field_[j]) {
            field_[j] = d + step;
            open.push({field_[j], j});
          }
        }
      }
    }
  }

  // The path of cell centres from `start` down the field to the goal (ComputeField first), its
  // ends replaced by the exact points; empty when the start's cell is not connected.
  std::vector<Vec2> PathFrom(const Vec2& start, const Vec2& goal) const {
    int i = CellIndex(start);
    if (i < 0 || field_[i] >= kUnreached) return {};
    std::vector<Vec2> path{start};
    while (field_[i] > 0.0f) {
      const int ix = i % nx_, iy = i / nx_;
      int next = i;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int jx = ix + dx, jy = iy + dy;
          if (jx < 0 || jy < 0 || jx >= nx_ || jy >= ny_) continue;
          const int j = Index(jx, jy);
          if (field_[j] < field_[next]) next = j;
        }
      }
      if (next == i) break;
      i = next;
      path.push_back(Centre(i % nx_, i / nx_));
    }
    path.back() = goal;
    return path;
  }

  // A lower bound (nearly: the grid's octile steps exceed a straight line by at most 8.24 %, and
  // a cell's width of slack covers where in its cell a point is) of the distance in the plane
  // from p to the goal the field was computed for; 0 where the field says nothing.
  double LowerBound(const Vec2& p) const {
    const int i = CellIndex(p);
    if (i < 0 || field_.empty() || field_[i] >= kUnreached) return 0.0;
    return std::max(0.0, field_[i] / 1.0824 - 2.0 * kCell);
  }

 private:
  int Index(int ix, int iy) const { return iy * nx_ + ix; }
  Vec2 Centre(int ix, int iy) const { return origin_ + kCell * Vec2(ix + 0.5, iy + 0.5); }
  int CellIndex(const Vec2& p) const {
    const int ix = static_cast<int>(std::floor((p.x() - origin_.x()) / kCell));
    const int iy = static_cast<int>(std::floor((p.y() - origin_.y()) / kCell));
    if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return -1;
    return Index(ix, iy);
  }

  static constexpr float kUnreached = std::numeric_limits<float>::infinity();
  Vec2 origin_ = Vec2::Zero();
  int nx_ = 0, ny_ = 0;
  std::vector<std::uint8_t> free_;
  std::vector<float> field_;
};

// Length, plus the price of clearance below the preferred, of travelling other than head first,
// and of turning (docs/planner.md). The heuristic (length and turning only) is admissible, so the
// roadmap search (A*) finds the cheapest roadmap path.
class RouteObjective : public ob::OptimizationObjective {
 public:
  RouteObjective(const ob::SpaceInformationPtr& si, const map::DistanceGrid& grid,
                 const Footprint& footprint, const PlannerSettings& settings)
      : ob::OptimizationObjective(si),
        grid_(grid),
        footprint_(footprint),
        settings_(settings),
        turn_radius_(0.5 * std::hypot(footprint.length, footprint.width)) {
    description_ = "wardfleet route cost";
  }

  ob::Cost stateCost(const ob::State*) const override { return identityCost(); }

  ob::Cost motionCost(const ob::State* s1, const ob::State* s2) const override {
    return ob::Cost(MotionCost(ToPose(s1), ToPose(s2)));
  }

  double MotionCost(const Pose2& a, const Pose2& b) const {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double length = std::hypot(dx, dy);
    const double turn = std::abs(Wrap(b.heading - a.heading));
    double factor = 1.0;
    if (length > 1e-9) {
      const double mid_heading = Wrap(a.heading + 0.5 * Wrap(b.heading - a.heading));
      const double off = Wrap(mid_heading - std::atan2(dy, dx));
      // 0 head first, 1 sideways (only when head first is preferred); going backwards costs far
      // more, since the drive rolls backwards only at a creep (eta_min of Eq. 25), carts too.
      const double c = std::cos(off);
      const double sideways = footprint_.head_first ? 1.0 - std::max(c, 0.0) : 0.0;
      const double misalignment = sideways + (c < 0.0 ? -5.0 * c : 0.0);
      factor += settings_.heading_weight * misalignment;
      // The clearance of the footprint's sides, sampled about every metre.
      const int samples = std::max(3, static_cast<int>(std::ceil(length)) + 1);
      double shortfall = 0.0;
      for (int k = 0; k < samples; ++k) {
        const double t = static_cast<double>(k) / (samples - 1);
        const double side = grid_.Distance({a.x + t * dx, a.y + t * dy}) - 0.5 * footprint_.width;
        shortfall += std::clamp(
            (settings_.preferred_clearance - side) / settings_.preferred_clearance, 0.0, 1.0);
      }
      factor += settings_.clearance_weight * shortfall / samples;
    }
    return length * factor + settings_.rotation_weight * turn_radius_ * turn;
  }

 private:
  const map::DistanceGrid& grid_;
  Footprint footprint_;
  PlannerSettings settings_;
  double turn_radius_;
};

// LazyPRM's roadmap (its graph, nearest-neighbour structure, connection strategy and lazy validity
// flags, and clearValidity() to repair it after a map change), searched by a lazy A* of our own.
// LazyPRM::solve searches the undirected graph with one weight per edge, computed once in the
// direction the edge happened to be made; our cost is not symmetric (head first is cheap,
// backwards dear), so the search computes each edge's cost in the direction it travels it.
// Vertices are never removed: an invalid vertex or edge is flagged and skipped, so indices stay
// dense and the search needs no re-indexing.
class Roadmap : public og::LazyPRM {
 public:
  using og::LazyPRM::LazyPRM;
  // OMPL 1.5's ~LazyPRM is defaulted and leaves the milestones' states allocated.
  ~Roadmap() override { freeMemory(); }
  static constexpr unsigned kInvalid =
      2;  // beside LazyPRM's VALIDITY_TRUE; cleared by clearValidity

  // Adds a milestone, or returns the one already within 5 cm and 1/64 turn of it (the state is
  // then freed): queries add milestones where robots go, and this keeps a server that plans all
  // day from growing its roadmap without bound along the corridors it uses. With `exact`, only a
  // milestone at exactly this pose is reused (a query's start and goal are kept bit for bit).
  Vertex Add(ob::State* state, bool exact = false) {
    const Pose2 p = ToPose(state);
    const auto cell = [](double v, double size) {
      return static_cast<std::int64_t>(std::floor(v / size)) & 0x1FFFFF;
    };
    const std::int64_t key =
        (cell(p.x, 0.05) << 42) | (cell(p.y, 0.05) << 21) | cell(p.heading + kPi, 2.0 * kPi / 64.0);
    if (const auto found = index_.find(key); found != index_.end()) {
      const Pose2 q = ToPose(stateProperty_[found->second]);
      if (!exact || (q.x == p.x && q.y == p.y && q.heading == p.heading)) {
        si_->freeState(state);
        return found->second;
      }
    }
    const Vertex v = addMilestone(state);
    indexProperty_[v] = vertices_.size();
    vertices_.push_back(v);
    index_.emplace(key, v);  // keeps the first one there
    return v;
  }
  std::size_t Size() const { return vertices_.size(); }

  void UseBoundedNeighbours(unsigned k, double range) {
    setConnectionStrategy(og::KBoundedStrategy<Vertex>(k, range, nn_));
    // An edge whose middle or quarters are not valid is not worth adding: it would only be found
    // invalid by the first query that tries it.
    setConnectionFilter([this](const Vertex& a, const Vertex& b) {
      ob::State* mid = si_->allocState();
      bool valid = true;
      for (double t : {0.5, 0.25, 0.75}) {
        si_->getStateSpace()->interpolate(stateProperty_[a], stateProperty_[b], t, mid);
        if (!(valid = si_->isValid(mid))) break;
      }
      si_->freeState(mid);
      return valid;
    });
  }

  struct Search {
    std::vector<Pose2> path;  // empty: start and goal not connected through valid elements
    int runs = 0;             // A* runs (one more after each invalid element found)
  };

  // Lazy A* from `start` to `goal`: search, check the path's unchecked vertices and edges, flag
  // the first invalid one and search again, at most `max_runs` times.
  template <typename CostFn, typename HeuristicFn>
  Search Find(Vertex start, Vertex goal, CostFn cost, HeuristicFn heuristic, int max_runs) {
    Search result;
    const std::size_t n = vertices_.size();
    std::vector<double> g(n), f(n);
    std::vector<std::size_t> parent(n);
    std::vector<Edge> via(n);
    std::vector<std::uint8_t> closed(n);
    std::vector<Pose2> pose(n);
    for (std::size_t i = 0; i < n; ++i) pose[i] = ToPose(stateProperty_[vertices_[i]]);
    const std::size_t s = indexProperty_[start], t = indexProperty_[goal];
    while (result.runs < max_runs) {
      ++result.runs;
      std::fill(g.begin(), g.end(), std::numeric_limits<double>::infinity());
      std::fill(closed.begin(), closed.end(), 0);
      using Entry = std::pair<double, std::size_t>;
      std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
      g[s] = 0.0;
      parent[s] = s;
      open.push({heuristic(pose[s]), s});
      bool reached = false;
      while (!open.empty()) {
        const std::size_t u = open.top().second;
        open.pop();
        if (closed[u]) continue;
        closed[u] = 1;
        if (u == t) {
          reached = true;
          break;
        }
        for (auto [it, end] = boost::out_edges(vertices_[u], g_); it != end; ++it) {
          if (edgeValidityProperty_[*it] & kInvalid) continue;
          const Vertex w = boost::target(*it, g_);
          if (vertexValidityProperty_[w] & kInvalid) continue;
          const std::size_t v = indexProperty_[w];
          if (closed[v]) continue;
          const double candidate = g[u] + cost(pose[u], pose[v]);
          if (candidate < g[v]) {
            g[v] = candidate;
            parent[v] = u;
            via[v] = *it;
            open.push({candidate + heuristic(pose[v]), v});
          }
        }
      }
      if (!reached) return result;
      std::vector<std::size_t> chain{t};
      while (chain.back() != s) chain.push_back(parent[chain.back()]);
      std::reverse(chain.begin(), chain.end());
      bool valid = true;
      for (std::size_t k = 0; k < chain.size() && valid; ++k) {
        unsigned& flags = vertexValidityProperty_[vertices_[chain[k]]];
        if (flags & VALIDITY_TRUE) continue;
        if (si_->isValid(stateProperty_[vertices_[chain[k]]])) {
          flags |= VALIDITY_TRUE;
        } else {
          flags |= kInvalid;
          valid = false;
        }
      }
      for (std::size_t k = 1; k < chain.size() && valid; ++k) {
        unsigned& flags = edgeValidityProperty_[via[chain[k]]];
        if (flags & VALIDITY_TRUE) continue;
        if (si_->checkMotion(stateProperty_[vertices_[chain[k - 1]]],
                             stateProperty_[vertices_[chain[k]]])) {
          flags |= VALIDITY_TRUE;
        } else {
          flags |= kInvalid;
          valid = false;
        }
      }
      if (!valid) continue;
      for (std::size_t k : chain) result.path.push_back(pose[k]);
      return result;
    }
    return result;
  }

 private:
  std::vector<Vertex> vertices_;
  std::unordered_map<std::int64_t, Vertex> index_;
};

class GridValidityChecker : public ob::StateValidityChecker {
 public:
  GridValidityChecker(const ob::SpaceInformationPtr& si, const map::DistanceGrid& grid,
                      const Footprint& footprint, double margin)
      : ob::StateValidityChecker(si), grid_(grid), footprint_(footprint), margin_(margin) {}

  bool isValid(const ob::State* state) const override {
    return si_->satisfiesBounds(state) &&
           grid_.FootprintFree(ToPose(state), footprint_.length, footprint_.width, margin_);
  }

  double clearance(const ob::State* state) const override {
    return grid_.FootprintClearance(ToPose(state), footprint_.length, footprint_.width);
  }

 private:
  const map::DistanceGrid& grid_;
  Footprint footprint_;
  double margin_;
};

// Uniform samples, and (half of them) samples near the current query's guide path with the heading
// of travel along it: the roadmap grows where the query needs it.
class GuidedSampler : public ob::StateSampler {
 public:
  GuidedSampler(const ob::StateSpace* space, const std::vector<Pose2>* guide)
      : ob::StateSampler(space), uniform_(space->allocDefaultStateSampler()), guide_(guide) {}

  void sampleUniform(ob::State* state) override {
    if (guide_->empty() || rng_.uniform01() < 0.5) {
      uniform_->sampleUniform(state);
      return;
    }
    const auto i =
        static_cast<std::size_t>(rng_.uniformInt(0, static_cast<int>(guide_->size()) - 1));
    const Pose2& g = (*guide_)[i];
    FromPose({g.x + rng_.gaussian(0.0, 0.25), g.y + rng_.gaussian(0.0, 0.25),
              g.heading + rng_.gaussian(0.0, 0.3)},
             state);
    space_->enforceBounds(state);
  }
  void sampleUniformNear(ob::State* state, const ob::State* near, double distance) override {
    uniform_->sampleUniformNear(state, near, distance);
  }
  void sampleGaussian(ob::State* state, const ob::State* mean, double stddev) override {
    uniform_->sampleGaussian(state, mean, stddev);
  }

 private:
  ob::StateSamplerPtr uniform_;
  const std::vector<Pose2>* guide_;
};

// How far a ray from `from` along the unit vector `dir` runs before it meets one of `faces`;
// infinity when it meets none. From a door's centre along its normal: the depth of the floor on
// that side (the door's own jambs run along the ray and are not met).
double FreeRun(const std::vector<controller::Segment>& faces, const Vec2& from, const Vec2& dir) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const controller::Segment& f : faces) {
    const Vec2 e = f.b - f.a;
    const double den = dir.x() * e.y() - dir.y() * e.x();
    if (std::abs(den) < 1e-12) continue;  // parallel
    const Vec2 w = f.a - from;
    const double t = (w.x() * e.y() - w.y() * e.x()) / den;      // along the ray
    const double u = (w.x() * dir.y() - w.y() * dir.x()) / den;  // along the face
    if (t > 1e-9 && u >= 0.0 && u <= 1.0) nearest = std::min(nearest, t);
  }
  return nearest;
}

}  // namespace

std::vector<Pose2> KeyPoses(const map::Facility& facility, const Footprint& footprint) {
  std::vector<Pose2> poses;
  const std::vector<controller::Segment> faces = facility.SolidFaces();
  for (const map::Door& door : facility.doors) {
    if (!door.open) continue;
    const Vec2 axis = facility.DoorAxis(door);
    const Vec2 normal(-axis.y(), axis.x());
    const double heading = std::atan2(normal.y(), normal.x());
    for (int k = -10; k <= 10; ++k) {
      const Vec2 p = door.position + 0.25 * k * normal;
      poses.push_back({p.x(), p.y(), heading});
      poses.push_back({p.x(), p.y(), Wrap(heading + kPi)});
    }
    // Turning through the door: the footprint's axis passes through a pivot on the door's centre
    // line at an angle to the wall, the footprint anywhere along that axis. A long bed crosses the
    // wall line steeply and turns while its far end is still in the opening; with room to leave
    // the door straight first (more than the footprint's length and half a metre before the far
    // wall), it turns round the door's middle.
    const auto turns = [&](double pivot, int nearest) {
      for (int k = -6; k <= 6; ++k) {
        const double tilt = heading + k * kPi / 24.0;  // 7.5 degree steps, up to 45 from normal
        const Vec2 dir(std::cos(tilt), std::sin(tilt));
        for (int j = -8; j <= 8; ++j) {
          if (std::abs(j) < nearest) continue;
          const Vec2 c = door.position + pivot * normal + 0.25 * j * dir;
          poses.push_back({c.x(), c.y(), Wrap(tilt)});
          poses.push_back({c.x(), c.y(), Wrap(tilt + kPi)});
        }
      }
    };
    turns(0.0, 0);
    // Off a corridor too narrow for that (no more than the footprint's length and half a metre
    // deep), the end swings round the jamb line, not round the middle of the wall: pivots a
    // quarter metre either side of the middle (about the wall's two faces), each with the
    // footprint's centre at least 0.75 m along the axis from it (its body in the corridor or
    // the room, its end at the pivot; nearer, the middle pivot's poses cover it).
    const double room = footprint.length + 0.5;
    if (FreeRun(faces, door.position, normal) <= room ||
        FreeRun(faces, door.position, -normal) <= room) {
      turns(0.25, 3);
      turns(-0.25, 3);
    }
  }
  for (const map::Place& place : facility.places) poses.push_back(place.pose);
  return poses;
}

class RoutePlanner::Impl {
 public:
  Impl(const map::DistanceGrid& grid, const Footprint& footprint, const PlannerSettings& settings,
       const std::vector<Pose2>& key_poses)
      : grid_(grid), footprint_(footprint), settings_(settings) {
    turn_radius_ = 0.5 * std::hypot(footprint.length, footprint.width);
    auto space = std::make_shared<ob::SE2StateSpace>();
    ob::RealVectorBounds bounds(2);
    bounds.setLow(0, grid.origin().x());
    bounds.setLow(1, grid.origin().y());
    bounds.setHigh(0, grid.origin().x() + grid.size_x() * grid.resolution());
    bounds.setHigh(1, grid.origin().y() + grid.size_y() * grid.resolution());
    space->setBounds(bounds);
    // A radian of turning moves the footprint's corners by its circumradius: weigh it so, and the
    // metric measures how far the footprint moves (what the check spacing is about).
    space->setSubspaceWeight(1, turn_radius_);
    space->setStateSamplerAllocator(
        [this](const ob::StateSpace* s) { return std::make_shared<GuidedSampler>(s, &guide_); });
    si_ = std::make_shared<ob::SpaceInformation>(space);
    si_->setStateValidityChecker(
        std::make_shared<GridValidityChecker>(si_, grid, footprint, CheckedMargin()));
    si_->setStateValidityCheckingResolution(settings.check_spacing / space->getMaximumExtent());
    si_->setup();
    objective_ = std::make_shared<RouteObjective>(si_, grid, footprint, settings);
    roadmap_ = std::make_shared<Roadmap>(si_, false);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si_);
    pdef->setOptimizationObjective(objective_);
    roadmap_->setProblemDefinition(pdef);
    roadmap_->setup();  // creates the nearest-neighbour structure the strategy below uses
    roadmap_->UseBoundedNeighbours(static_cast<unsigned>(settings.neighbours), settings.max_edge);
    BuildRoadmap(key_poses);
    revision_ = grid.revision();
    reach_.Build(grid, 0.5 * footprint.width + settings.margin);
  }

  bool Valid(const Pose2& pose) const {
    return pose.x >= grid_.origin().x() && pose.y >= grid_.origin().y() &&
           grid_.FootprintFree(pose, footprint_.length, footprint_.width, CheckedMargin());
  }

  double Clearance(const std::vector<Pose2>& poses) const {
    double least = std::numeric_limits<double>::infinity();
    for (const Pose2& p : Densify(poses, settings_.check_spacing, turn_radius_)) {
      least = std::min(least, grid_.FootprintClearance(p, footprint_.length, footprint_.width));
    }
    return least;
  }

  Route Plan(const Pose2& start, const Pose2& goal) {
    Route route;
    for (const Pose2* p : {&start, &goal}) {
      if (!std::isfinite(p->x) || !std::isfinite(p->y) || !std::isfinite(p->heading)) {
        throw std::invalid_argument("route " + std::string(p == &start ? "start" : "goal") +
                                    " pose is not finite");
      }
    }
    if (grid_.revision() != revision_) {
      // The map changed: every roadmap edge and milestone is checked again when a route uses it.
      roadmap_->clearValidity();
      reach_.Build(grid_, 0.5 * footprint_.width + settings_.margin);
      revision_ = grid_.revision();
    }
    if (!Valid(start)) {
      // A robot the controller left a few centimetres inside the margin (the walls' fields and the
      // MPC's constraints keep it off the wall, not off the margin) starts from the nearest valid
      // pose it reaches by a short straight motion that touches nothing.
      const std::optional<Pose2> recovered = RecoverStart(start);
      if (!recovered) {
        route.status = RouteStatus::kInvalidStart;
        route.reason = Describe("start", start);
        return route;
      }
      Route rest = Plan(*recovered, goal);
      if (!rest.ok()) return rest;
      rest.poses.insert(rest.poses.begin(), start);
      rest.length = PathLength(rest.poses);
      rest.min_clearance = Clearance(rest.poses);
      return rest;
    }
    if (!Valid(goal)) {
      route.status = RouteStatus::kInvalidGoal;
      route.reason = Describe("goal", goal);
      return route;
    }
    reach_.ComputeField({goal.x, goal.y}, {start.x, start.y});
    const std::vector<Vec2> corridor = reach_.PathFrom({start.x, start.y}, {goal.x, goal.y});
    if (corridor.empty()) {
      route.status = RouteStatus::kNoRoute;
      route.reason = "no passage at least " +
                     controller::FormatFixed(footprint_.width + 2.0 * settings_.margin, 2) +
                     " m wide (the footprint's width and the margin both sides) connects " +
                     FmtPose(start) + " and " + FmtPose(goal);
      return route;
    }
    SeedGuide(corridor);
    // Turning on the spot at either end (a bed leaves its bay head first after turning there).
    for (const Pose2* end : {&start, &goal}) {
      for (int k = 0; k < 16; ++k) AddIfValid({end->x, end->y, Wrap(end->heading + k * kPi / 8.0)});
    }

    const auto add = [this](const Pose2& pose) {
      ob::State* state = si_->allocState();
      FromPose(pose, state);
      return roadmap_->Add(state, /*exact=*/true);
    };
    const auto start_vertex = add(start);
    const auto goal_vertex = add(goal);
    const auto cost = [this](const Pose2& a, const Pose2& b) {
      return objective_->MotionCost(a, b);
    };
    const double weight = settings_.search_weight;
    const double rotation = settings_.rotation_weight * turn_radius_;
    const auto heuristic = [&](const Pose2& p) {
      const double length =
          std::max(std::hypot(goal.x - p.x, goal.y - p.y), reach_.LowerBound({p.x, p.y}));
      return weight * (length + rotation * std::abs(Wrap(goal.heading - p.heading)));
    };
    // When the roadmap does not connect them, grow it near the corridor path (the sampler draws
    // there while guide_ is set) and search again.
    std::vector<Pose2> raw;
    int used = 0;
    ob::StateSamplerPtr sampler = si_->allocStateSampler();
    while (used < settings_.max_iterations) {
      const Roadmap::Search found = roadmap_->Find(start_vertex, goal_vertex, cost, heuristic,
                                                   settings_.max_iterations - used);
      used += found.runs;
      if (!found.path.empty()) {
        raw = found.path;
        break;
      }
      for (int k = 0; k < 50 && used < settings_.max_iterations; ++k, ++used) {
        ob::State* state = si_->allocState();
        sampler->sampleUniform(state);
        if (si_->isValid(state)) {
          roadmap_->Add(state);
        } else {
          si_->freeState(state);
        }
      }
    }
    route.iterations = used;
    guide_.clear();
    if (raw.empty()) {
      route.status = RouteStatus::kTimeout;
      route.reason = "no route found in " + std::to_string(settings_.max_iterations) +
                     " planner iterations, although a passage wide enough for the footprint's "
                     "width exists: a turn or a door on the way may be too tight for its length";
      return route;
    }
    route.poses = RoundCorners(Refine(Shortcut(raw)));
    // The planner's goal is met exactly, but keep the caller's pose bit for bit at both ends.
    route.poses.front() = start;
    route.poses.back() = goal;
    route.length = PathLength(route.poses);
    route.min_clearance = Clearance(route.poses);
    route.status = RouteStatus::kOk;
    return route;
  }

  std::size_t Milestones() const { return roadmap_->milestoneCount(); }

  // The valid pose nearest to an invalid `start` (in the SE(2) metric: metres, and radians times
  // the footprint's circumradius) within start_recovery, reached from start by a straight motion
  // along which the footprint overlaps nothing; std::nullopt when start overlaps something or
  // there is none.
  std::optional<Pose2> RecoverStart(const Pose2& start) const {
    if (settings_.start_recovery <= 0.0) return std::nullopt;
    if (grid_.FootprintClearance(start, footprint_.length, footprint_.width) <= 0.0) {
      return std::nullopt;
    }
    std::optional<Pose2> best;
    double best_cost = std::numeric_limits<double>::infinity();
    const double step = 0.5 * grid_.resolution() + 0.02;
    for (double r = step; r <= settings_.start_recovery + 1e-9; r += step) {
      for (int k = 0; k < 16; ++k) {
        const double a = 2.0 * kPi * k / 16.0;
        for (double dh : {0.0, 0.1, -0.1, 0.2, -0.2}) {
          const Pose2 p{start.x + r * std::cos(a), start.y + r * std::sin(a),
                        Wrap(start.heading + dh)};
          const double cost = r + std::abs(dh) * turn_radius_;
          if (cost >= best_cost || !Valid(p)) continue;
          bool free = true;
          for (int i = 1; i <= 8 && free; ++i) {
            const Pose2 q = Interpolate(start, p, i / 8.0);
            free = grid_.FootprintClearance(q, footprint_.length, footprint_.width) > 0.0;
          }
          if (free) {
            best = p;
            best_cost = cost;
          }
        }
      }
      if (best) break;  // the nearest ring with a valid pose
    }
    return best;
  }

  // The margin the grid is asked for: the promised one plus half a cell, which covers the grid's
  // interpolated distances reading up to about a centimetre more than the exact geometry near
  // corners (measured against the facility's pieces: tests/planner/route_test.cpp).
  double CheckedMargin() const { return settings_.margin + 0.5 * grid_.resolution(); }

 private:
  std::string Describe(const char* which, const Pose2& pose) const {
    const Vec2 lo = grid_.origin();
    const Vec2 hi = lo + grid_.resolution() * Vec2(grid_.size_x(), grid_.size_y());
    if (pose.x < lo.x() || pose.y < lo.y() || pose.x > hi.x() || pose.y > hi.y()) {
      return std::string(which) + " " + FmtPose(pose) + " is outside the map";
    }
    const double c = grid_.FootprintClearance(pose, footprint_.length, footprint_.width);
    return std::string(which) + " " + FmtPose(pose) + ": the " +
           controller::FormatFixed(footprint_.length, 1) + " x " +
           controller::FormatFixed(footprint_.width, 1) + " m footprint " +
           (c <= 0.0 ? std::string("overlaps an obstacle")
                     : "is " + controller::FormatFixed(c, 2) +
                           " m from an obstacle, less than the margin " +
                           controller::FormatFixed(settings_.margin, 2) + " m");
  }

  void AddIfValid(const Pose2& pose) {
    if (!Valid(pose)) return;
    ob::State* state = si_->allocState();
    FromPose(pose, state);
    roadmap_->Add(state);
  }

  void BuildRoadmap(const std::vector<Pose2>& key_poses) {
    const double step = settings_.lattice_spacing;
    const double needed = 0.5 * footprint_.width + settings_.margin;
    const int nx = static_cast<int>(grid_.size_x() * grid_.resolution() / step);
    const int ny = static_cast<int>(grid_.size_y() * grid_.resolution() / step);
    for (const Pose2& p : key_poses) AddIfValid(p);
    for (int iy = 0; iy < ny; ++iy) {
      for (int ix = 0; ix < nx; ++ix) {
        const Vec2 c = grid_.origin() + step * Vec2(ix + 0.5, iy + 0.5);
        if (grid_.Distance(c) < needed) continue;
        for (int k = 0; k < settings_.lattice_headings; ++k) {
          AddIfValid({c.x(), c.y(), Wrap(2.0 * kPi * k / settings_.lattice_headings)});
        }
      }
    }
  }

  // Milestones along the coarse corridor path, headed the way of travel, every lattice spacing;
  // the sampler also draws near them while this query runs.
  void SeedGuide(const std::vector<Vec2>& corridor) {
    guide_.clear();
    double since = 0.0;
    for (std::size_t i = 1; i < corridor.size(); ++i) {
      const Vec2 d = corridor[i] - corridor[i - 1];
      const double heading = std::atan2(d.y(), d.x());
      since += d.norm();
      if (since < settings_.lattice_spacing && i + 1 < corridor.size()) continue;
      since = 0.0;
      // The direction of travel, smoothed over the neighbouring cells so that a staircase of
      // diagonal and straight steps reads as one direction.
      const std::size_t lo = i >= 3 ? i - 3 : 0;
      const std::size_t hi = std::min(corridor.size() - 1, i + 3);
      const Vec2 ahead = corridor[hi] - corridor[lo];
      const double along = ahead.norm() > 1e-9 ? std::atan2(ahead.y(), ahead.x()) : heading;
      guide_.push_back({corridor[i].x(), corridor[i].y(), along});
    }
    for (const Pose2& g : guide_) AddIfValid(g);
  }

  bool MotionValid(const Pose2& a, const Pose2& b) const {
    const double move =
        std::hypot(b.x - a.x, b.y - a.y) + turn_radius_ * std::abs(Wrap(b.heading - a.heading));
    const int steps = std::max(1, static_cast<int>(std::ceil(move / settings_.check_spacing)));
    for (int k = 1; k <= steps; ++k) {
      if (!Valid(Interpolate(a, b, static_cast<double>(k) / steps))) return false;
    }
    return true;
  }

  // Deterministic shortcutting: from each kept waypoint, a far later waypoint that a direct, valid
  // motion reaches at no more cost (by the route objective) than the way round. Found by
  // doubling the reach while it works, then halving back from the first that does not: a few long
  // checks per waypoint rather than one per later waypoint.
  std::vector<Pose2> Shortcut(const std::vector<Pose2>& p) const {
    std::vector<double> along(p.size(), 0.0);  // cost along the path from p[0]
    for (std::size_t j = 1; j < p.size(); ++j) {
      along[j] = along[j - 1] + objective_->MotionCost(p[j - 1], p[j]);
    }
    const auto works = [&](std::size_t i, std::size_t j) {
      return objective_->MotionCost(p[i], p[j]) <= along[j] - along[i] + 1e-9 &&
             MotionValid(p[i], p[j]);
    };
    std::vector<Pose2> out{p.front()};
    std::size_t i = 0;
    while (i + 1 < p.size()) {
      const std::size_t last = p.size() - 1;
      std::size_t good = i + 1, step = 1;
      std::size_t bad = last + 1;
      while (good < last) {
        const std::size_t j = std::min(last, i + 2 * step);
        if (!works(i, j)) {
          bad = j;
          break;
        }
        good = j;
        step *= 2;
      }
      while (bad - good > 1) {
        const std::size_t j = good + (bad - good) / 2;
        if (works(i, j)) {
          good = j;
        } else {
          bad = j;
        }
      }
      out.push_back(p[good]);
      i = good;
    }
    return out;
  }

  // OMPL's shortcutting between random points along the segments (not only waypoints), judged by
  // the route objective in the direction of travel; seeded, so repeatable given the seed.
  std::vector<Pose2> Refine(const std::vector<Pose2>& p) const {
    if (p.size() < 3 || settings_.simplify_passes == 0) return p;
    og::PathGeometric path(si_);
    ob::State* state = si_->allocState();
    for (const Pose2& pose : p) {
      FromPose(pose, state);
      path.append(state);
    }
    si_->freeState(state);
    og::PathSimplifier simplifier(si_, ob::GoalPtr(), objective_);
    for (int pass = 0; pass < settings_.simplify_passes; ++pass) {
      if (!simplifier.shortcutPath(path, 0, 0, 0.5)) break;
    }
    std::vector<Pose2> out;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) out.push_back(ToPose(path.getState(i)));
    return out;
  }

  // Corner cutting (Chaikin): each corner is replaced by two points a quarter of the way along its
  // two legs (at most 1.5 m from it), where the straight motion between them is valid. Three
  // rounds round a corner into a curve the time parameterisation can take at speed.
  std::vector<Pose2> RoundCorners(std::vector<Pose2> p) const {
    for (int round = 0; round < 3 && p.size() > 2; ++round) {
      std::vector<Pose2> out{p.front()};
      for (std::size_t i = 1; i + 1 < p.size(); ++i) {
        const Pose2& a = p[i - 1];
        const Pose2& v = p[i];
        const Pose2& b = p[i + 1];
        const double la = std::hypot(v.x - a.x, v.y - a.y);
        const double lb = std::hypot(b.x - v.x, b.y - v.y);
        if (la < 1e-6 || lb < 1e-6) {
          out.push_back(v);
          continue;
        }
        const Pose2 c1 = Interpolate(v, a, std::min(0.25, 1.5 / la));
        const Pose2 c2 = Interpolate(v, b, std::min(0.25, 1.5 / lb));
        if (MotionValid(c1, c2)) {
          out.push_back(c1);
          out.push_back(c2);
        } else {
          out.push_back(v);
        }
      }
      out.push_back(p.back());
      p = std::move(out);
    }
    return p;
  }

  const map::DistanceGrid& grid_;
  Footprint footprint_;
  PlannerSettings settings_;
  double turn_radius_ = 0.0;
  ob::SpaceInformationPtr si_;
  std::shared_ptr<RouteObjective> objective_;
  std::shared_ptr<Roadmap> roadmap_;
  std::vector<Pose2> guide_;
  CoarseReach reach_;
  std::uint64_t revision_ = 0;
};

RoutePlanner::RoutePlanner(const map::DistanceGrid& grid, Footprint footprint,
                           PlannerSettings settings, const std::vector<Pose2>& key_poses)
    : grid_(grid), footprint_(footprint), settings_(settings) {
  settings_.Validate();
  if (!(footprint.length > 0.0) || !(footprint.width > 0.0) || !std::isfinite(footprint.length) ||
      !std::isfinite(footprint.width)) {
    throw std::invalid_argument("RoutePlanner: footprint " + std::to_string(footprint.length) +
                                " x " + std::to_string(footprint.width) + " m is not positive");
  }
  // OMPL's console is process-global; its per-query INFO lines would drown a server's log.
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  impl_ = std::make_unique<Impl>(grid_, footprint_, settings_, key_poses);
}

RoutePlanner::~RoutePlanner() = default;

Route RoutePlanner::Plan(const Pose2& start, const Pose2& goal) { return impl_->Plan(start, goal); }
bool RoutePlanner::Valid(const Pose2& pose) const { return impl_->Valid(pose); }
double RoutePlanner::RouteClearance(const std::vector<Pose2>& poses) const {
  return impl_->Clearance(poses);
}
std::size_t RoutePlanner::RoadmapMilestones() const { return impl_->Milestones(); }

}  // namespace wardfleet::planner
