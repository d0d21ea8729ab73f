// Collision-free transfers through OMPL (the only file that includes OMPL).
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include "sweep/core/check.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/transit.h"

namespace sweep::motion {

namespace ob = ompl::base;
namespace og = ompl::geometric;

std::vector<std::string> CollisionFreeTransitConfig::Validate() const {
  std::vector<std::string> p;
  if (planner != "rrtconnect" && planner != "rrtstar" && planner != "bitstar" && planner != "prm")
    p.push_back(fmt::format("planner must be rrtconnect, rrtstar, bitstar or prm, got '{}'", planner));
  if (!(time_budget_s > 0) || !std::isfinite(time_budget_s))
    p.push_back(fmt::format("time_budget_s must be > 0, got {}", time_budget_s));
  if (!std::isfinite(clearance_m)) p.push_back(fmt::format("clearance_m must be finite, got {}", clearance_m));
  if (max_checks < 0) p.push_back(fmt::format("max_checks must be >= 0, got {}", max_checks));
  if (!(resolution > 0) || !std::isfinite(resolution))
    p.push_back(fmt::format("resolution must be > 0, got {}", resolution));
  if (!(base_box_margin_m >= 0)) p.push_back(fmt::format("base_box_margin_m must be >= 0, got {}", base_box_margin_m));
  return p;
}

bool StraightLineFree(const SceneClearance& clearance, const Eigen::VectorXd& qa,
                      const Eigen::VectorXd& qb, double clearance_m, double resolution, int* checks,
                      const std::vector<geometry::Vec3>& served) {
  robot::KinematicsWorkspace ws(clearance.model());
  const double span = (qb - qa).cwiseAbs().maxCoeff();
  const int steps = std::max(1, static_cast<int>(std::ceil(span / resolution)));
  Eigen::VectorXd q(qa.size());
  for (int s = 0; s <= steps; ++s) {
    q = qa + (static_cast<double>(s) / steps) * (qb - qa);
    if (checks) ++*checks;
    if (!clearance.AtLeast(q.data(), ws, clearance_m, served.data(), static_cast<int>(served.size()))) return false;
  }
  return true;
}

namespace {

// A uniform sampler with its own seed, so that a transit's plan does not depend on what the
// process planned before (OMPL's default samplers draw their seeds from one global sequence).
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

double Length(const std::vector<Eigen::VectorXd>& v) {
  double l = 0;
  for (std::size_t i = 1; i < v.size(); ++i) l += (v[i] - v[i - 1]).norm();
  return l;
}

}  // namespace

CollisionFreeTransit PlanCollisionFreeTransit(const SceneClearance& clearance,
                                              const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                                              const CollisionFreeTransitConfig& config,
                                              const StopCondition& stop) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad transit planner config: {}", fmt::join(problems, "; "));
  const robot::RobotModel& model = clearance.model();
  const int n = model.num_joints();
  SWEEP_THROW_UNLESS(qa.size() == n && qb.size() == n, "transit configurations must have {} values", n);
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); });

  const auto t0 = std::chrono::steady_clock::now();
  CollisionFreeTransit out;
  auto finish = [&]() {
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.length = Length(out.vertices);
    if (model.has_planar_base())
      for (std::size_t i = 1; i < out.vertices.size(); ++i)
        out.base_length_m += (out.vertices[i].head<2>() - out.vertices[i - 1].head<2>()).norm();
    return out;
  };
  robot::KinematicsWorkspace ws(model);
  for (const auto* end : {&qa, &qb}) {
    const ClearanceResult c = clearance.Evaluate(end->data(), ws);
    if (c.clearance < config.clearance_m) {
      out.planner = config.planner;
      out.failure = fmt::format("the {} configuration is in collision: {} has clearance {:.3f} m < {:.3f} m at ({:.3f}, {:.3f}, {:.3f})",
                                end == &qa ? "start" : "goal", clearance.Describe(c.sphere), c.clearance,
                                config.clearance_m, c.at.x(), c.at.y(), c.at.z());
      ++out.checks;
      return finish();
    }
    const double tool = clearance.ToolClearance(ws, config.served.data(), static_cast<int>(config.served.size()));
    if (tool < 0) {
      out.planner = config.planner;
      out.failure = fmt::format("the {} configuration has the tool {:.3f} m inside the scene more than {:.2f} m "
                                "from the waypoints it serves", end == &qa ? "start" : "goal", -tool,
                                clearance.tool_exempt_m());
      ++out.checks;
      return finish();
    }
  }
  if (StraightLineFree(clearance, qa, qb, config.clearance_m, config.resolution, &out.checks, config.served)) {
    out.solved = out.straight = true;
    out.planner = "straight";
    out.vertices = {qa, qb};
    return finish();
  }

  // The joint space, bounded by the limits; unbounded joints (continuous, a wide base) get a
  // box around the start and goal.
  auto space = std::make_shared<ob::RealVectorStateSpace>(static_cast<unsigned>(n));
  ob::RealVectorBounds bounds(static_cast<unsigned>(n));
  for (int j = 0; j < n; ++j) {
    const auto& jt = model.joint(j);
    const double a = std::min(qa[j], qb[j]), b = std::max(qa[j], qb[j]);
    double lo, hi;
    const bool base_xy = model.has_planar_base() && j < 2;
    if (base_xy) {
      lo = a - config.base_box_margin_m;
      hi = b + config.base_box_margin_m;
    } else if (jt.type == robot::JointType::kRevolute && (jt.continuous || !jt.bounded())) {
      lo = a - M_PI;
      hi = b + M_PI;
    } else {
      lo = a - 2.0;
      hi = b + 2.0;
    }
    if (jt.bounded()) {
      lo = std::max(lo, jt.lower);
      hi = std::min(hi, jt.upper);
    }
    if (!(hi > lo)) hi = lo + 1e-9;
    bounds.setLow(static_cast<unsigned>(j), lo);
    bounds.setHigh(static_cast<unsigned>(j), hi);
  }
  space->setBounds(bounds);
  const std::uint_fast32_t seed = config.seed;
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) { return std::make_shared<SeededSampler>(s, seed); });
  og::SimpleSetup ss(space);
  auto si = ss.getSpaceInformation();
  std::atomic<long> checks{0};  // PRM checks from its own thread
  ss.setStateValidityChecker([&](const ob::State* st) {
    const double* v = st->as<ob::RealVectorStateSpace::StateType>()->values;
    checks.fetch_add(1, std::memory_order_relaxed);
    return clearance.AtLeast(v, ws, config.clearance_m, config.served.data(), static_cast<int>(config.served.size()));
  });
  si->setStateValidityCheckingResolution(
      std::min(0.5, config.resolution / std::max(space->getMaximumExtent(), 1e-9)));
  ob::ScopedState<> start(space), goal(space);
  for (int j = 0; j < n; ++j) {
    start[static_cast<unsigned>(j)] = qa[j];
    goal[static_cast<unsigned>(j)] = qb[j];
  }
  ss.setStartAndGoalStates(start, goal);
  ob::PlannerPtr planner;
  if (config.planner == "rrtconnect") planner = std::make_shared<og::RRTConnect>(si);
  else if (config.planner == "rrtstar") planner = std::make_shared<og::RRTstar>(si);
  else if (config.planner == "bitstar") planner = std::make_shared<og::BITstar>(si);
  else planner = std::make_shared<og::PRM>(si);
  ss.setPlanner(planner);
  ss.setup();
  const long max_checks = config.max_checks;
  const auto ptc = ob::plannerOrTerminationCondition(
      ob::timedPlannerTerminationCondition(config.time_budget_s),
      ob::PlannerTerminationCondition([&stop, &checks, max_checks] {
        return stop.should_stop() || (max_checks > 0 && checks.load(std::memory_order_relaxed) >= max_checks);
      }));
  const ob::PlannerStatus status = ss.solve(ptc);
  out.planner = config.planner;
  out.checks += static_cast<int>(checks.load());
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    const bool by_checks = max_checks > 0 && checks.load() >= max_checks;
    out.failure = stop.should_stop() ? "transit planning stopped"
                  : by_checks ? fmt::format("{} found no collision-free path within {} validity checks", config.planner,
                                            max_checks)
                              : fmt::format("{} found no collision-free path within {:.2f} s", config.planner,
                                            config.time_budget_s);
    return finish();
  }
  const og::PathGeometric& path = ss.getSolutionPath();
  std::vector<Eigen::VectorXd> raw;
  for (std::size_t i = 0; i < path.getStateCount(); ++i) {
    const double* v = path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
    raw.push_back(Eigen::Map<const Eigen::VectorXd>(v, n));
  }
  raw.front() = qa;
  raw.back() = qb;
  // Greedy shortcuts: from each kept vertex jump to the farthest one it sees in a straight line.
  out.vertices.push_back(raw.front());
  for (std::size_t i = 0; i + 1 < raw.size();) {
    std::size_t j = raw.size() - 1;
    while (j > i + 1 && !StraightLineFree(clearance, raw[i], raw[j], config.clearance_m,
                                          config.resolution, &out.checks, config.served))
      --j;
    out.vertices.push_back(raw[j]);
    i = j;
  }
  out.solved = true;
  return finish();
}

}  // namespace sweep::motion
