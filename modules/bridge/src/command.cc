#include "sweep/bridge/command.h"

#include <algorithm>
#include <cmath>

#include "sweep/core/check.h"

namespace sweep::bridge {

MonotoneCubic::MonotoneCubic(std::vector<double> t, std::vector<double> q, int n)
    : t_(std::move(t)), q_(std::move(q)), n_(n) {
  SWEEP_THROW_UNLESS(n >= 1, "an interpolant needs at least one joint, got {}", n);
  SWEEP_THROW_UNLESS(!t_.empty(), "an interpolant needs at least one point");
  const std::size_t K = t_.size(), nz = static_cast<std::size_t>(n);
  SWEEP_THROW_UNLESS(q_.size() == K * nz, "{} positions for {} points of {} joints (expected {})", q_.size(), K, n,
                     K * nz);
  for (std::size_t k = 0; k < K; ++k) {
    SWEEP_THROW_UNLESS(std::isfinite(t_[k]), "time of point {} is {}", k, t_[k]);
    SWEEP_THROW_UNLESS(k == 0 || t_[k] > t_[k - 1], "times must increase: point {} at {} s after {} s", k, t_[k],
                       t_[k - 1]);
    for (std::size_t i = 0; i < nz; ++i)
      SWEEP_THROW_UNLESS(std::isfinite(q_[k * nz + i]), "position of joint {} at point {} is {}", i, k,
                         q_[k * nz + i]);
  }
  m_.assign(q_.size(), 0.0);
  for (std::size_t k = 1; k + 1 < K; ++k) {
    const double h0 = t_[k] - t_[k - 1], h1 = t_[k + 1] - t_[k];
    for (std::size_t i = 0; i < nz; ++i) {
      const double s0 = (q_[k * nz + i] - q_[(k - 1) * nz + i]) / h0;
      const double s1 = (q_[(k + 1) * nz + i] - q_[k * nz + i]) / h1;
      if (s0 * s1 <= 0) continue;  // a local extremum (or flat): zero tangent
      const double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
      m_[k * nz + i] = (w1 + w2) / (w1 / s0 + w2 / s1);
    }
  }
}

std::size_t MonotoneCubic::Segment(double t, std::size_t hint) const {
  if (t_.size() < 2) return 0;
  std::size_t seg = std::min(hint, t_.size() - 2);
  while (seg + 2 < t_.size() && t_[seg + 1] <= t) ++seg;
  return seg;
}

void MonotoneCubic::Sample(std::size_t seg, double t, int i, double* q, double* v) const {
  const std::size_t nz = static_cast<std::size_t>(n_);
  if (t_.size() < 2) {
    *q = q_[static_cast<std::size_t>(i)];
    *v = 0;
    return;
  }
  const std::size_t a = seg * nz + static_cast<std::size_t>(i), b = a + nz;
  const double h = t_[seg + 1] - t_[seg], s = std::clamp((t - t_[seg]) / h, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  *q = (2 * s3 - 3 * s2 + 1) * q_[a] + (s3 - 2 * s2 + s) * h * m_[a] + (-2 * s3 + 3 * s2) * q_[b] +
       (s3 - s2) * h * m_[b];
  *v = (6 * s2 - 6 * s) / h * q_[a] + (3 * s2 - 4 * s + 1) * m_[a] + (-6 * s2 + 6 * s) / h * q_[b] +
       (3 * s2 - 2 * s) * m_[b];
}

namespace {

// The fastest speed from which braking in steps of dv = amax dt (v, v - dv, v - 2 dv, ... while
// positive, each for dt) covers at most the distance e >= 0. That distance is piecewise linear
// in v, D(v) = dt (p v - dv p (p - 1) / 2) with p = ceil(v / dv) steps, and equals the
// quadratic v^2 / (2 amax) + v dt / 2 at multiples of dv; between them the quadratic is below
// it, so its root vc (the bound used before) could overshoot the target by up to amax dt^2 / 8.
// The exact root is in the piece of vc or the one below.
double BrakingSpeed(double e, double amax, double dt) {
  if (!(e > 0)) return 0;
  const double dv = amax * dt;
  const double vc = amax * (-dt / 2 + std::sqrt(dt * dt / 4 + 2 * e / amax));
  double p = std::max(1.0, std::ceil(vc / dv));
  double v = (e / dt + dv * p * (p - 1) / 2) / p;
  if (p > 1 && v <= (p - 1) * dv) {
    p -= 1;
    v = (e / dt + dv * p * (p - 1) / 2) / p;
  }
  return std::max(0.0, std::min(v, vc));
}

// The command at q + v dt, clamped into the position limits (flagged).
JointCommand Moved(const JointLimit& limit, double q, double v, double dt, JointCommand c) {
  c.v = v;
  c.q = q + v * dt;
  if (c.q < limit.lower || c.q > limit.upper) {
    c.q = std::clamp(c.q, limit.lower, limit.upper);
    c.position_clamped = true;
  }
  return c;
}

}  // namespace

JointCommand LimitStep(const JointLimit& limit, double q, double v_prev, double qd, double vd, double dt) {
  JointCommand c;
  const double amax = limit.acceleration, vmax = limit.velocity;
  const double e = qd - q;
  double v = e / dt;
  // Braking bound: never faster than what still lets the joint meet the target's velocity
  // with deceleration amax in the remaining steps.
  const double vb = BrakingSpeed(std::abs(e), amax, dt) + (vd * e > 0 ? std::abs(vd) : 0.0);
  if (std::abs(v) > vb) {
    c.acceleration_limited = std::abs(v) > vb * (1 + 1e-9);  // not for a rounding error
    v = std::copysign(vb, v);
  }
  if (std::abs(v) > vmax) {
    v = std::copysign(vmax, v);
    c.velocity_limited = true;
  }
  const double dv = amax * dt;
  if (v > v_prev + dv * (1 + 1e-9)) {
    v = v_prev + dv;
    c.acceleration_limited = true;
  } else if (v < v_prev - dv * (1 + 1e-9)) {
    v = v_prev - dv;
    c.acceleration_limited = true;
  }
  return Moved(limit, q, v, dt, c);
}

void StopDecelerations(const std::vector<JointLimit>& limits, const double* v, int n, double* decel) {
  double t_stop = 0;
  for (int i = 0; i < n; ++i) t_stop = std::max(t_stop, std::abs(v[i]) / limits[static_cast<std::size_t>(i)].acceleration);
  for (int i = 0; i < n; ++i) decel[i] = t_stop > 0 ? std::abs(v[i]) / t_stop : 0.0;
}

JointCommand StopStep(const JointLimit& limit, double q, double v, double decel, double dt) {
  const double dv = decel * dt;
  v = v > 0 ? std::max(0.0, v - dv) : std::min(0.0, v + dv);
  if (std::abs(v) < 1e-12) v = 0;
  return Moved(limit, q, v, dt, {});
}

}  // namespace sweep::bridge
