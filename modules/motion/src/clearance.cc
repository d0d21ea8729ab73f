#include "sweep/motion/clearance.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <map>
#include <set>

#include "sweep/core/log.h"

namespace sweep::motion {

using geometry::Vec3;
// The spheres checked against an empty field (the robot's own bodies alone): none.
const std::vector<int> kNone;

SceneClearance::SceneClearance(const robot::RobotModel& model, const DistanceField& field,
                               const ClearanceConfig& config)
    : model_(model), field_(field) {
  const auto& spheres = model.collision_spheres();
  const int n = model.num_joints();
  if (config.self_collision && !spheres.empty()) self_ = std::make_shared<const SelfCollision>(model, config.self);
  std::set<std::string> excepted(config.contact_links.begin(), config.contact_links.end());
  std::set<std::string> tool;
  for (const auto& s : spheres)
    if (s.body == n - 1 || s.body < 0) tool.insert(s.link);  // fixed to the tool, or never moves
  if (config.contact_links.empty() && config.auto_ground_contact && n > 0) {
    robot::KinematicsWorkspace ws(model);
    Eigen::VectorXd q = model.MidConfiguration();
    if (model.has_planar_base()) q.head<3>().setZero();
    robot::ForwardKinematics(model, q.data(), ws);
    for (const auto& s : spheres) {
      if (tool.count(s.link)) continue;
      if (robot::SphereCenter(model, ws, s).z() - s.radius <= config.ground_height_m) excepted.insert(s.link);
    }
    if (!excepted.empty())
      log::Debug("links {} stand on the floor and are not checked against the scene",
                 fmt::join(excepted, ", "));
  }
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    if (!excepted.count(spheres[i].link) && !tool.count(spheres[i].link)) checked_.push_back(static_cast<int>(i));
    if (tool.count(spheres[i].link) && spheres[i].body >= 0 && !excepted.count(spheres[i].link))
      tool_.push_back(static_cast<int>(i));
  }
  tool_exempt_m_ = config.tool_exempt_m;
  excepted.insert(tool.begin(), tool.end());
  excepted_.assign(excepted.begin(), excepted.end());
  // Per body: the checked spheres and a sphere around them (centroid, farthest reach).
  bounds_ = BoundBodies(model, checked_);
}

bool SceneClearance::SelfFree(const double* q, robot::KinematicsWorkspace& ws) const {
  robot::ForwardKinematics(model_, q, ws);
  return !self_ || self_->AtLeast(ws, 0.0);
}

bool SceneClearance::AtLeast(const double* q, robot::KinematicsWorkspace& ws, double threshold) const {
  robot::ForwardKinematics(model_, q, ws);
  if (self_ && !self_->AtLeast(ws, 0.0)) return false;
  if (field_.empty()) return true;  // the robot's own bodies alone (no scene)
  const auto& spheres = model_.collision_spheres();
  const double slack = field_.voxel();
  for (const auto& b : bounds_) {
    const Vec3 c = BoundCenter(ws, b);
    if (field_.Distance(c) - b.radius - slack >= threshold) continue;
    for (int i : b.spheres) {
      const auto& s = spheres[static_cast<std::size_t>(i)];
      if (field_.Distance(robot::SphereCenter(model_, ws, s)) - s.radius < threshold) return false;
    }
  }
  return true;
}

ClearanceResult SceneClearance::Evaluate(const robot::KinematicsWorkspace& ws) const {
  ClearanceResult r;
  r.clearance = field_.max_distance();
  if (field_.empty()) return r;
  const auto& spheres = model_.collision_spheres();
  for (int i : checked_) {
    const auto& s = spheres[static_cast<std::size_t>(i)];
    const Vec3 c = robot::SphereCenter(model_, ws, s);
    const double d = field_.Distance(c) - s.radius;
    if (d < r.clearance || r.sphere < 0) {
      r.clearance = d;
      r.sphere = i;
      r.at = c;
    }
  }
  return r;
}

ClearanceResult SceneClearance::Evaluate(const double* q, robot::KinematicsWorkspace& ws) const {
  robot::ForwardKinematics(model_, q, ws);
  return Evaluate(ws);
}

double SceneClearance::PushDirection(const robot::KinematicsWorkspace& ws, double margin, double* g) const {
  const int n = model_.num_joints();
  std::fill(g, g + n, 0.0);
  const auto& spheres = model_.collision_spheres();
  robot::Jacobian J(6, n);
  double deficit = 0;
  for (int i : field_.empty() ? kNone : checked_) {
    const auto& s = spheres[static_cast<std::size_t>(i)];
    const Vec3 c = robot::SphereCenter(model_, ws, s);
    Vec3 grad;
    const double d = field_.Distance(c, &grad) - s.radius;
    if (d >= margin) continue;
    deficit += margin - d;
    robot::PointJacobian(model_, ws, s.body, c, J);
    const Eigen::VectorXd gi = J.topRows<3>().transpose() * grad;
    for (int j = 0; j < n; ++j) g[j] += (margin - d) * gi[j];
  }
  if (self_) deficit += self_->PushDirection(ws, margin, g);  // and apart from itself
  return deficit;
}

double SceneClearance::SelfDistance(const robot::KinematicsWorkspace& ws) const {
  return self_ ? self_->Evaluate(ws).distance : field_.max_distance();
}

bool SceneClearance::ToolExempt(const Vec3& c, double r, const Vec3* served, int n) const {
  for (int k = 0; k < n; ++k)
    if ((c - served[k]).norm() - r <= tool_exempt_m_) return true;
  return false;
}

template <typename F>
void SceneClearance::ForEachCheckedTool(const robot::KinematicsWorkspace& ws, const Vec3* served, int n, F&& f) const {
  if (field_.empty()) return;
  const auto& spheres = model_.collision_spheres();
  for (int i : tool_) {
    const auto& s = spheres[static_cast<std::size_t>(i)];
    const Vec3 x = robot::SphereCenter(model_, ws, s);
    if (!ToolExempt(x, s.radius, served, n)) f(field_.Distance(x) - s.radius);
  }
}

double SceneClearance::ToolClearance(const robot::KinematicsWorkspace& ws, const Vec3* served, int n) const {
  double c = field_.max_distance();
  ForEachCheckedTool(ws, served, n, [&](double d) { c = std::min(c, d); });
  return c;
}

double SceneClearance::ToolPenalty(const robot::KinematicsWorkspace& ws, const Vec3* served, int n) const {
  double pen = 0;
  ForEachCheckedTool(ws, served, n, [&](double d) {
    if (d < 0) pen += d * d;
  });
  return pen;
}

bool SceneClearance::AtLeast(const double* q, robot::KinematicsWorkspace& ws, double threshold, const Vec3* served,
                             int n) const {
  if (!AtLeast(q, ws, threshold)) return false;  // leaves ws at q
  return tool_.empty() || ToolClearance(ws, served, n) >= 0.0;
}

double SceneClearance::BaseClearance(const robot::KinematicsWorkspace& ws) const {
  const auto& spheres = model_.collision_spheres();
  const int base = model_.base_joints();
  double c = field_.max_distance();
  if (field_.empty()) return c;
  for (int i : checked_) {
    const auto& s = spheres[static_cast<std::size_t>(i)];
    if (s.body >= base) continue;
    c = std::min(c, field_.Distance(robot::SphereCenter(model_, ws, s)) - s.radius);
  }
  return c;
}

double SceneClearance::Penalty(const robot::KinematicsWorkspace& ws, double margin) const {
  const auto& spheres = model_.collision_spheres();
  double pen = 0;
  for (int i : field_.empty() ? kNone : checked_) {
    const auto& s = spheres[static_cast<std::size_t>(i)];
    const double d = field_.Distance(robot::SphereCenter(model_, ws, s)) - s.radius;
    if (d < margin) pen += (margin - d) * (margin - d);
  }
  if (self_) pen += self_->Penalty(ws, margin);
  return pen;
}

std::string SceneClearance::Describe(int sphere) const {
  if (sphere < 0) return "no collision sphere";
  const auto& s = model_.collision_spheres()[static_cast<std::size_t>(sphere)];
  return fmt::format("sphere {} (r {:.3f} m) of link '{}'", sphere, s.radius, s.link);
}

}  // namespace sweep::motion
