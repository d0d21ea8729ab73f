#include "sweep/motion/self_collision.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::motion {

using geometry::Vec3;

namespace {
constexpr double kFar = 1e9;
}

SelfCollision::SelfCollision(const robot::RobotModel& model, const SelfCollisionConfig& config) : model_(model) {
  SWEEP_THROW_UNLESS(config.samples >= 0 && config.always_fraction > 0 && config.always_fraction <= 1,
                     "self-collision config: samples must be >= 0 and always_fraction in (0, 1], got {} and {}",
                     config.samples, config.always_fraction);
  const auto& spheres = model.collision_spheres();
  std::set<std::string> links;
  std::vector<int> all(spheres.size());
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    all[i] = static_cast<int>(i);
    links.insert(spheres[i].link);
  }
  for (const auto& [a, b] : config.allowed)
    for (const auto& l : {a, b})
      SWEEP_THROW_UNLESS(links.count(l), "self-collision allowed pair ({}, {}): the robot has no collision geometry "
                         "on link '{}'", a, b, l);
  bodies_ = BoundBodies(model, all);  // in chain order, the root (-1) first
  auto allowed = [&](const std::string& x, const std::string& y) {
    for (const auto& [a, b] : config.allowed)
      if ((a == x && b == y) || (a == y && b == x)) return true;
    return false;
  };
  // Candidate pairs: bodies two or more apart among those with spheres.
  std::vector<Pair> candidates;
  for (std::size_t i = 0; i < bodies_.size(); ++i)
    for (std::size_t j = i + 2; j < bodies_.size(); ++j) {
      Pair p{static_cast<int>(i), static_cast<int>(j), {}};
      for (int sa : bodies_[i].spheres)
        for (int sb : bodies_[j].spheres) {
          const auto& la = spheres[static_cast<std::size_t>(sa)].link;
          const auto& lb = spheres[static_cast<std::size_t>(sb)].link;
          if (!allowed(la, lb)) p.spheres.push_back({sa, sb});
        }
      if (!p.spheres.empty()) candidates.push_back(std::move(p));
    }
  for (std::size_t i = 0; i + 1 < bodies_.size(); ++i)
    excluded_.push_back(fmt::format("{} and {}: neighbours in the chain",
                                    spheres[static_cast<std::size_t>(bodies_[i].spheres[0])].link,
                                    spheres[static_cast<std::size_t>(bodies_[i + 1].spheres[0])].link));
  for (const auto& [a, b] : config.allowed) excluded_.push_back(fmt::format("{} and {}: allowed in config", a, b));
  // Always in contact: overlapping in nearly every random configuration (the base joints do
  // not move bodies relative to each other; unbounded joints are sampled over one turn).
  const int n = model.num_joints();
  std::vector<int> hits(candidates.size(), 0);
  if (config.samples > 0 && n > 0) {
    std::mt19937_64 rng(config.seed);
    robot::KinematicsWorkspace ws(model);
    Eigen::VectorXd q = model.MidConfiguration();
    for (int k = 0; k < config.samples; ++k) {
      for (int j = model.base_joints(); j < n; ++j) {
        const auto& jt = model.joint(j);
        const double lo = jt.bounded() ? jt.lower : -M_PI, hi = jt.bounded() ? jt.upper : M_PI;
        q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
      robot::ForwardKinematics(model, q.data(), ws);
      const auto& centers = Centers(ws);
      for (std::size_t c = 0; c < candidates.size(); ++c) {
        int sa, sb;
        const BodyBound& b = bodies_[static_cast<std::size_t>(candidates[c].b)];
        if (PairDistance(centers, BoundCenter(ws, b), b.radius, candidates[c], 0.0, &sa, &sb) < 0) ++hits[c];
      }
    }
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    const double share = config.samples > 0 ? static_cast<double>(hits[c]) / config.samples : 0.0;
    if (config.samples > 0 && share >= config.always_fraction) {
      const auto& s = spheres[static_cast<std::size_t>(candidates[c].spheres[0].first)];
      const auto& t = spheres[static_cast<std::size_t>(candidates[c].spheres[0].second)];
      excluded_.push_back(fmt::format("{} and {}: overlap in {:.0f} % of {} random configurations", s.link, t.link,
                                      100 * share, config.samples));
    } else {
      pairs_.push_back(std::move(candidates[c]));
    }
  }
  log::Debug("robot '{}': {} body pairs checked for self-collision; not checked: {}", model.name(), pairs_.size(),
             fmt::join(excluded_, "; "));
}

// The world centres of every sphere, once per query (a body pair's loop would otherwise
// transform each sphere once per partner).
const std::vector<Vec3>& SelfCollision::Centers(const robot::KinematicsWorkspace& ws) const {
  thread_local std::vector<Vec3> c;
  const auto& spheres = model_.collision_spheres();
  c.resize(spheres.size());
  for (const BodyBound& b : bodies_)
    for (int i : b.spheres) c[static_cast<std::size_t>(i)] = robot::SphereCenter(model_, ws, spheres[static_cast<std::size_t>(i)]);
  return c;
}

double SelfCollision::PairDistance(const std::vector<Vec3>& c, const Vec3& center_b, double radius_b, const Pair& p,
                                   double stop_below, int* sa, int* sb) const {
  const auto& spheres = model_.collision_spheres();
  double best = kFar;
  int skip = -1;  // a sphere of a found too far from b's bounding sphere to matter
  // With an early stop (AtLeast) a sphere as far from b's bound as the threshold cannot matter
  // either, however far the closest pair found so far.
  const double early = stop_below > -kFar ? stop_below : kFar;
  for (const auto& [i, j] : p.spheres) {
    if (i == skip) continue;
    const auto& s = spheres[static_cast<std::size_t>(i)];
    const Vec3& ci = c[static_cast<std::size_t>(i)];
    if ((ci - center_b).norm() - s.radius - radius_b >= std::min(best, early)) {
      skip = i;
      continue;
    }
    const auto& t = spheres[static_cast<std::size_t>(j)];
    const double d = (ci - c[static_cast<std::size_t>(j)]).norm() - s.radius - t.radius;
    if (d < best) {
      best = d;
      *sa = i;
      *sb = j;
      if (best < stop_below) return best;
    }
  }
  return best;
}

SelfCollisionResult SelfCollision::Evaluate(const robot::KinematicsWorkspace& ws) const {
  SelfCollisionResult r;
  r.distance = kFar;
  const auto& c = Centers(ws);
  for (const auto& p : pairs_) {
    const BodyBound& a = bodies_[static_cast<std::size_t>(p.a)];
    const BodyBound& b = bodies_[static_cast<std::size_t>(p.b)];
    const Vec3 cb = BoundCenter(ws, b);
    if ((BoundCenter(ws, a) - cb).norm() - a.radius - b.radius >= r.distance) continue;
    int sa = -1, sb = -1;
    const double d = PairDistance(c, cb, b.radius, p, -kFar, &sa, &sb);
    if (d < r.distance) {
      r.distance = d;
      r.a = sa;
      r.b = sb;
    }
  }
  return r;
}

bool SelfCollision::AtLeast(const robot::KinematicsWorkspace& ws, double threshold) const {
  const std::vector<Vec3>* c = nullptr;  // transformed only when a body pair is close
  for (const auto& p : pairs_) {
    const BodyBound& a = bodies_[static_cast<std::size_t>(p.a)];
    const BodyBound& b = bodies_[static_cast<std::size_t>(p.b)];
    const Vec3 cb = BoundCenter(ws, b);
    if ((BoundCenter(ws, a) - cb).norm() - a.radius - b.radius >= threshold) continue;
    if (!c) c = &Centers(ws);
    int sa, sb;
    if (PairDistance(*c, cb, b.radius, p, threshold, &sa, &sb) < threshold) return false;
  }
  return true;
}

template <typename F>
void SelfCollision::ForEachClose(const robot::KinematicsWorkspace& ws, double margin, F&& f) const {
  const auto& spheres = model_.collision_spheres();
  const std::vector<Vec3>* c = nullptr;
  for (const auto& p : pairs_) {
    const BodyBound& a = bodies_[static_cast<std::size_t>(p.a)];
    const BodyBound& b = bodies_[static_cast<std::size_t>(p.b)];
    const Vec3 cb = BoundCenter(ws, b);
    if ((BoundCenter(ws, a) - cb).norm() - a.radius - b.radius >= margin) continue;
    if (!c) c = &Centers(ws);
    int skip = -1;
    for (const auto& [i, j] : p.spheres) {
      if (i == skip) continue;
      const auto& s = spheres[static_cast<std::size_t>(i)];
      const Vec3& cs = (*c)[static_cast<std::size_t>(i)];
      if ((cs - cb).norm() - s.radius - b.radius >= margin) {
        skip = i;
        continue;
      }
      const auto& t = spheres[static_cast<std::size_t>(j)];
      const Vec3& ct = (*c)[static_cast<std::size_t>(j)];
      const double d = (cs - ct).norm() - s.radius - t.radius;
      if (d < margin) f(s, cs, t, ct, d);
    }
  }
}

double SelfCollision::Penalty(const robot::KinematicsWorkspace& ws, double margin) const {
  double pen = 0;
  ForEachClose(ws, margin, [&](const auto&, const Vec3&, const auto&, const Vec3&, double d) {
    pen += (margin - d) * (margin - d);
  });
  return pen;
}

double SelfCollision::PushDirection(const robot::KinematicsWorkspace& ws, double margin, double* g) const {
  const int n = model_.num_joints();
  robot::Jacobian Ja(6, n), Jb(6, n);
  double deficit = 0;
  ForEachClose(ws, margin, [&](const robot::CollisionSphere& s, const Vec3& cs, const robot::CollisionSphere& t,
                               const Vec3& ct, double d) {
    const Vec3 diff = cs - ct;
    const double len = diff.norm();
    if (len < 1e-12) return;  // concentric: no direction to separate along
    const Vec3 u = diff / len;
    robot::PointJacobian(model_, ws, s.body, cs, Ja);
    robot::PointJacobian(model_, ws, t.body, ct, Jb);
    const Eigen::VectorXd gi = (Ja.topRows<3>() - Jb.topRows<3>()).transpose() * u;
    for (int j = 0; j < n; ++j) g[j] += (margin - d) * gi[j];
    deficit += margin - d;
  });
  return deficit;
}

std::string SelfCollision::Describe(const SelfCollisionResult& r) const {
  if (r.a < 0) return "no body pair is checked for self-collision";
  const auto& spheres = model_.collision_spheres();
  const auto& la = spheres[static_cast<std::size_t>(r.a)].link;
  const auto& lb = spheres[static_cast<std::size_t>(r.b)].link;
  return r.distance < 0 ? fmt::format("link '{}' and link '{}' overlap by {:.3f} m", la, lb, -r.distance)
                        : fmt::format("link '{}' and link '{}' are {:.3f} m apart", la, lb, r.distance);
}

}  // namespace sweep::motion
