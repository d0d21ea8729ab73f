// Collision-free transfers through OMPL (the only file that includes OMPL).
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <set>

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
#include "sweep/motion/distance_field.h"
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
  SWEEP_THROW_UNLESS(!config.fix_base || !model.has_planar_base() || (qa.head<3>() - qb.head<3>()).norm() < 1e-9,
                     "a transfer with a fixed base needs the same base pose at both ends");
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
    if (config.fix_base && model.has_planar_base() && j < 3) {
      lo = hi = qa[j];
    } else if (base_xy) {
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
  if (config.fix_base && model.has_planar_base())
    for (auto& r : raw) r.head<3>() = qa.head<3>();  // (sampled within 1e-9 of it)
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

// ------------------------------------------------------------------------------------------
// The floor and base moves in SE(2).

FloorMap::FloorMap(const SceneClearance& clearance, double low_m) : clearance_(clearance) {
  const robot::RobotModel& model = clearance.model();
  const auto& spheres = model.collision_spheres();
  std::set<int> other(clearance.checked_spheres().begin(), clearance.checked_spheres().end());
  other.insert(clearance.tool_spheres().begin(), clearance.tool_spheres().end());
  robot::KinematicsWorkspace ws(model);
  Eigen::VectorXd q = model.MidConfiguration();
  if (model.has_planar_base()) q.head<3>().setZero();
  robot::ForwardKinematics(model, q.data(), ws);
  for (int i = 0; i < static_cast<int>(spheres.size()); ++i) {
    const auto& sp = spheres[static_cast<std::size_t>(i)];
    if (sp.body < 0 || other.count(i)) continue;
    contact_.push_back(i);
    const geometry::Vec3 at = robot::SphereCenter(model, ws, sp);
    high_ = std::max(high_, at.z() + sp.radius);
    foot_reach_ = std::max(foot_reach_, at.head<2>().norm() + sp.radius);
  }
  double widest = 0;
  for (int i : contact_) widest = std::max(widest, spheres[static_cast<std::size_t>(i)].radius);
  std::vector<geometry::Vec3> band;
  if (!contact_.empty())
    for (const auto& p : clearance.field().points())
      if (p.z() > low_m && p.z() < high_) band.emplace_back(p.x(), p.y(), 0.0);
  DistanceFieldConfig fc;
  fc.voxel_m = std::max(clearance.field().voxel(), 0.01);
  fc.max_distance_m = widest + 0.3;  // (a footprint's distance is the field's less its radius)
  field_ = std::make_shared<const DistanceField>(DistanceField::FromPoints(band, fc));
}

std::size_t FloorMap::obstacle_points() const { return field_->points().size(); }

double FloorMap::Clearance(const robot::KinematicsWorkspace& ws) const {
  const auto& spheres = clearance_.model().collision_spheres();
  double worst = field_->max_distance();
  if (field_->empty()) return worst;
  for (int i : contact_) {
    const auto& sp = spheres[static_cast<std::size_t>(i)];
    const geometry::Vec3 c = robot::SphereCenter(clearance_.model(), ws, sp);
    worst = std::min(worst, field_->Distance(geometry::Vec3(c.x(), c.y(), 0.0)) - sp.radius);
  }
  return worst;
}

bool FloorMap::Free(const robot::KinematicsWorkspace& ws, double margin) const {
  return field_->empty() || Clearance(ws) >= margin + 0.75 * field_->voxel();
}

bool FloorMap::LineFree(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, double resolution) const {
  if (field_->empty()) return true;
  robot::KinematicsWorkspace ws(clearance_.model());
  const double joints = (qb - qa).cwiseAbs().maxCoeff();
  const double feet = clearance_.model().has_planar_base()
                          ? std::hypot(qb[0] - qa[0], qb[1] - qa[1]) + foot_reach_ * std::abs(qb[2] - qa[2])
                          : 0.0;
  const int steps = std::max(1, static_cast<int>(std::ceil(std::max(joints, feet) / resolution)));
  for (int s = 0; s <= steps; ++s) {
    const Eigen::VectorXd q = qa + (static_cast<double>(s) / steps) * (qb - qa);
    robot::ForwardKinematics(clearance_.model(), q.data(), ws);
    if (!Free(ws)) return false;
  }
  return true;
}

namespace {

struct Pose2 {
  double x, y, yaw;
};

}  // namespace

CollisionFreeTransit PlanBaseTransit(const SceneClearance& clearance, const FloorMap* floor,
                                     const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                                     const CollisionFreeTransitConfig& config, const StopCondition& stop) {
  const auto problems = config.Validate();
  SWEEP_THROW_UNLESS(problems.empty(), "bad transit planner config: {}", fmt::join(problems, "; "));
  const robot::RobotModel& model = clearance.model();
  const int n = model.num_joints();
  SWEEP_THROW_UNLESS(model.has_planar_base(), "a base transit needs a planar base (robot '{}' has none)", model.name());
  SWEEP_THROW_UNLESS(qa.size() == n && qb.size() == n, "transit configurations must have {} values", n);
  SWEEP_THROW_UNLESS(config.stow.size() == 0 || config.stow.size() == n, "the stow arm has {} values, robot '{}' has {} joints",
                     config.stow.size(), model.name(), n);
  static std::once_flag quiet;
  std::call_once(quiet, [] { ompl::msg::setLogLevel(ompl::msg::LOG_ERROR); });
  const auto t0 = std::chrono::steady_clock::now();
  CollisionFreeTransit out;
  out.planner = "se2-" + config.planner;
  auto finish = [&]() {
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.length = Length(out.vertices);
    for (std::size_t i = 1; i < out.vertices.size(); ++i)
      out.base_length_m += (out.vertices[i].head<2>() - out.vertices[i - 1].head<2>()).norm();
    return out;
  };
  robot::KinematicsWorkspace ws(model);
  const int served_n = static_cast<int>(config.served.size());
  long checks = 0;
  auto valid = [&](const Eigen::VectorXd& q) {
    ++checks;
    return clearance.AtLeast(q.data(), ws, config.clearance_m, config.served.data(), served_n) &&
           (!floor || floor->Free(ws));
  };
  // Why q is not free ("": it is), for the failure message.
  auto blocked = [&](const Eigen::VectorXd& q) -> std::string {
    if (!clearance.AtLeast(q.data(), ws, config.clearance_m, config.served.data(), served_n)) return "in the scene";
    if (floor && !floor->Free(ws)) return fmt::format("a foot {:.2f} m in an obstacle on the floor", -floor->Clearance(ws));
    return "";
  };
  auto with_base = [](Eigen::VectorXd q, const Pose2& p) {
    q[0] = p.x;
    q[1] = p.y;
    q[2] = p.yaw;
    return q;
  };
  // How far any sphere can move per unit of base motion: 1 + R per radian of yaw, R the
  // farthest sphere from the base's axis at either carried arm.
  double reach = 0;
  for (const auto* q : {&qa, &qb, &config.stow}) {
    if (q->size() != n) continue;
    Eigen::VectorXd z = *q;
    z.head<3>().setZero();
    robot::ForwardKinematics(model, z.data(), ws);
    for (const auto& sp : model.collision_spheres())
      reach = std::max(reach, robot::SphereCenter(model, ws, sp).head<2>().norm() + sp.radius);
  }
  const Pose2 pa{qa[0], qa[1], qa[2]}, pb{qb[0], qb[1], qb[2]};
  if (config.planner == "prm") {  // its roadmap grows in a second thread: the checks share one workspace
    out.failure = "se2-prm is not offered: PRM checks states from a second thread";
    return finish();
  }
  if (!valid(qa) || !valid(qb)) {
    robot::KinematicsWorkspace probe(model);
    const bool start_free = clearance.AtLeast(qa.data(), probe, config.clearance_m, config.served.data(), served_n) &&
                            (!floor || floor->Free(probe));
    out.failure = fmt::format("the {} configuration is not free (scene, tool rule, self-collision or footprint)",
                              start_free ? "goal" : "start");
    out.checks = static_cast<int>(checks);
    return finish();
  }
  // The straight line in the joint space (all joints at once, as PlanCollisionFreeTransit's
  // first try), here with the footprints checked too.
  // A joint-space line, checked every `resolution` of a joint's step and of a sphere's motion
  // by the base (x-y, and yaw at the reach).
  auto line_free = [&](const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
    const double moves = std::max((v - u).cwiseAbs().maxCoeff(),
                                  std::hypot(v[0] - u[0], v[1] - u[1]) + reach * std::abs(v[2] - u[2]));
    const int steps = std::max(1, static_cast<int>(std::ceil(moves / config.resolution)));
    for (int s = 1; s < steps; ++s)
      if (!valid(u + (static_cast<double>(s) / steps) * (v - u))) return false;
    return true;
  };
  {
    if (line_free(qa, qb)) {
      out.solved = out.straight = true;
      out.planner = "straight";
      out.vertices = {qa, qb};
      out.checks = static_cast<int>(checks);
      return finish();
    }
  }
  // The carried arm: qa's (changed at qb's base), qb's (changed at qa's base), or the stow
  // arm (changed at both), each with a share of the budgets.
  std::vector<Eigen::VectorXd> carries{qa, qb};
  if (config.stow.size() == n) carries.push_back(config.stow);
  const double share = 1.0 / static_cast<double>(carries.size());
  // The checks are the budget that binds, shared out; the seconds are an outer bound on the
  // whole call (what is left of them), shared out only when there is no check budget (so
  // that the plan does not depend on the machine's speed: a sanitizer build is 10x slower).
  auto seconds_for = [&](double part) {
    if (config.max_checks == 0) return config.time_budget_s * part;
    const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return std::max(1e-3, config.time_budget_s - spent);
  };
  const char* carry_names[] = {"qa's arm", "qb's arm", "the stow arm"};
  std::vector<std::string> why;  // per carried arm, why it did not work
  for (std::size_t attempt = 0; attempt < carries.size() && !out.solved; ++attempt) {
    const Eigen::VectorXd& carry = carries[attempt];
    const Eigen::VectorXd at_a = with_base(carry, pa), at_b = with_base(carry, pb);
    if (!valid(at_a) || !valid(at_b)) {
      why.push_back(fmt::format("{} at {} base is {}", carry_names[attempt], valid(at_a) ? "qb's" : "qa's",
                                blocked(valid(at_a) ? at_b : at_a)));
      continue;
    }
    // The arm changes at the ends at a fixed base: the straight line, else planned in the joint
    // space with the base held (a share of the budget each).
    auto change = [&](const Eigen::VectorXd& from, const Eigen::VectorXd& to, std::vector<Eigen::VectorXd>* path) {
      if (from == to) {
        *path = {from};
        return true;
      }
      CollisionFreeTransitConfig fixed = config;
      fixed.fix_base = true;
      fixed.stow.resize(0);
      fixed.max_checks = config.max_checks > 0
                             ? std::max<long>(1, static_cast<long>(static_cast<double>(config.max_checks) * share / 4))
                             : 0;  // (the floor plan gets half the share)
      fixed.time_budget_s = seconds_for(share / 4);
      const CollisionFreeTransit arm = PlanCollisionFreeTransit(clearance, from, to, fixed, stop);
      checks += arm.checks;
      *path = arm.vertices;
      return arm.solved;
    };
    std::vector<Eigen::VectorXd> change_a, change_b;
    const bool free_a = change(qa, at_a, &change_a), free_b = free_a && change(at_b, qb, &change_b);
    if (!free_a || !free_b) {
      why.push_back(fmt::format("{}: no free change of arm at {} base", carry_names[attempt], free_a ? "qb's" : "qa's"));
      continue;
    }
    // The base's poses as points (x, y, w yaw) of a box, w = the reach: a straight step of
    // length L moves no sphere by more than sqrt(2) L. The yaw is a plain interval (within the
    // joint's limits, else a half turn beyond qa's and qb's): no wrap, so the path ends at qb's
    // yaw and not a full turn from it.
    const double w = std::max(reach, 0.05);
    auto space = std::make_shared<ob::RealVectorStateSpace>(3);
    ob::RealVectorBounds bounds(3);
    for (int j = 0; j < 3; ++j) {
      const auto& jt = model.joint(j);
      const double margin = j < 2 ? config.base_box_margin_m : M_PI;
      double lo = std::min(qa[j], qb[j]) - margin, hi = std::max(qa[j], qb[j]) + margin;
      if (jt.bounded()) {
        lo = std::max(lo, jt.lower);
        hi = std::min(hi, jt.upper);
      }
      if (!(hi > lo)) hi = lo + 1e-9;
      const double scale = j == 2 ? w : 1.0;
      bounds.setLow(static_cast<unsigned>(j), lo * scale);
      bounds.setHigh(static_cast<unsigned>(j), hi * scale);
    }
    space->setBounds(bounds);
    const std::uint_fast32_t seed = config.seed + static_cast<unsigned>(attempt);
    space->setStateSamplerAllocator(
        [seed](const ob::StateSpace* sp) { return std::make_shared<SeededSampler>(sp, seed); });
    og::SimpleSetup ss(space);
    auto si = ss.getSpaceInformation();
    auto pose = [w](const ob::State* st) {
      const double* v = st->as<ob::RealVectorStateSpace::StateType>()->values;
      return Pose2{v[0], v[1], v[2] / w};
    };
    long planner_checks = 0;
    ss.setStateValidityChecker([&](const ob::State* st) {
      ++planner_checks;
      return valid(with_base(carry, pose(st)));
    });
    si->setStateValidityCheckingResolution(
        std::min(0.5, config.resolution / std::sqrt(2.0) / std::max(space->getMaximumExtent(), 1e-9)));
    ob::ScopedState<> start(space), goal(space);
    start[0] = pa.x;
    start[1] = pa.y;
    start[2] = pa.yaw * w;
    goal[0] = pb.x;
    goal[1] = pb.y;
    goal[2] = pb.yaw * w;
    ss.setStartAndGoalStates(start, goal);
    ob::PlannerPtr planner;
    if (config.planner == "rrtconnect") planner = std::make_shared<og::RRTConnect>(si);
    else if (config.planner == "rrtstar") planner = std::make_shared<og::RRTstar>(si);
    else planner = std::make_shared<og::BITstar>(si);
    ss.setPlanner(planner);
    ss.setup();
    const long max_checks =
        config.max_checks > 0 ? std::max<long>(1, static_cast<long>(static_cast<double>(config.max_checks) * share / 2)) : 0;
    const auto ptc = ob::plannerOrTerminationCondition(
        ob::timedPlannerTerminationCondition(seconds_for(share / 2)),
        ob::PlannerTerminationCondition([&stop, &planner_checks, max_checks] {
          return stop.should_stop() || (max_checks > 0 && planner_checks >= max_checks);
        }));
    const ob::PlannerStatus status = ss.solve(ptc);  // (valid() counts the checks)
    if (status != ob::PlannerStatus::EXACT_SOLUTION) {
      why.push_back(stop.should_stop() ? "transit planning stopped"
                                       : fmt::format("{}: no path on the floor within its budget", carry_names[attempt]));
      continue;
    }
    const og::PathGeometric& path = ss.getSolutionPath();
    std::vector<Pose2> raw;
    for (std::size_t i = 0; i < path.getStateCount(); ++i) raw.push_back(pose(path.getState(i)));
    raw.front() = pa;
    raw.back() = pb;
    // Greedy shortcuts, each piece checked at `resolution` of sphere motion.
    auto piece_free = [&](const Pose2& u, const Pose2& v) { return line_free(with_base(carry, u), with_base(carry, v)); };
    std::vector<Pose2> kept{raw.front()};
    for (std::size_t i = 0; i + 1 < raw.size();) {
      std::size_t j = raw.size() - 1;
      while (j > i + 1 && !piece_free(raw[i], raw[j])) --j;
      if (j == i + 1 && !piece_free(raw[i], raw[j])) break;  // (the planner's own piece: checked)
      kept.push_back(raw[j]);
      i = j;
    }
    if (kept.size() < 2 || std::abs(kept.back().x - pb.x) + std::abs(kept.back().y - pb.y) + std::abs(kept.back().yaw - pb.yaw) > 1e-12) {
      why.push_back(fmt::format("{}: a piece of the path is not free at the check resolution", carry_names[attempt]));
      continue;
    }
    // The arm's change at qa's base, the base's path with the arm carried, the change at qb's.
    out.vertices.assign(change_a.begin(), change_a.end() - 1);
    for (const auto& p : kept) out.vertices.push_back(with_base(carry, p));
    out.vertices.insert(out.vertices.end(), change_b.begin() + 1, change_b.end());
    // Greedy shortcuts over the whole in the joint space: an arm change merges into the base's
    // motion where the line is free (every vertex is a stop of the time scaling).
    std::vector<Eigen::VectorXd> whole{out.vertices.front()};
    for (std::size_t i = 0; i + 1 < out.vertices.size();) {
      std::size_t j = out.vertices.size() - 1;
      while (j > i + 1 && !line_free(out.vertices[i], out.vertices[j])) --j;
      whole.push_back(out.vertices[j]);
      i = j;
    }
    out.vertices = std::move(whole);
    out.vertices.front() = qa;
    out.vertices.back() = qb;
    out.solved = true;
    out.failure.clear();
  }
  if (!out.solved)
    out.failure = fmt::format("{}: no carried arm works ({})", out.planner, fmt::join(why, "; "));
  out.checks = static_cast<int>(checks);
  return finish();
}

}  // namespace sweep::motion
