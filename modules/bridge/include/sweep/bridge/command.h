#pragma once
// The streaming loop's two pure parts (docs/interfaces.md#safety), kept apart from its clock and
// its backend so that each is tested alone: the interpolant that gives the desired state at any
// time of a trajectory, and the limiter that turns a desired state into the next command of a
// joint within its limits. The loop (streamer.h) composes them once per period; neither
// allocates after construction.

#include <cstddef>
#include <vector>

#include "sweep/bridge/limits.h"

namespace sweep::bridge {

/// A piecewise cubic Hermite interpolant through K points of n joints, continuous in position
/// and velocity, with the tangents of F. N. Fritsch and J. Butland ("A method for constructing
/// local monotone piecewise cubic interpolants", SIAM J. Sci. Stat. Comput. 5(2), 1984: the
/// weighted harmonic mean of the neighbouring slopes, zero at a local extremum) and zero
/// velocity at both ends (the robot starts and ends at rest). Monotone between points: no
/// overshoot, so points inside the position limits give positions inside.
class MonotoneCubic {
 public:
  /// `t`: K >= 1 increasing times (s); `q`: K x n positions, row-major. Throws sweep::Error
  /// (kInvalidArgument) naming the first problem (sizes that do not match, times not
  /// increasing, a non-finite number).
  MonotoneCubic(std::vector<double> t, std::vector<double> q, int n);

  /// The segment [t_s, t_s+1] that holds time t (the first or the last one outside the
  /// points' times), searched forward from `hint`: times queried in increasing order cost
  /// O(1) each. 0 when there is one point.
  std::size_t Segment(double t, std::size_t hint = 0) const;
  /// Position and velocity of joint i at time t in segment `seg` (t clamped to the segment;
  /// the one point's position and zero velocity when there is one).
  void Sample(std::size_t seg, double t, int i, double* q, double* v) const;

  std::size_t points() const { return t_.size(); }
  int joints() const { return n_; }
  double start() const { return t_.front(); }
  double end() const { return t_.back(); }
  /// Position of joint i at point k.
  double position(std::size_t k, int i) const { return q_[k * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i)]; }
  /// The tangent (velocity) of joint i at point k.
  double tangent(std::size_t k, int i) const { return m_[k * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i)]; }

 private:
  std::vector<double> t_, q_, m_;
  int n_ = 0;
};

/// One joint's next command and what limited it.
struct JointCommand {
  double q = 0;  ///< position to send
  double v = 0;  ///< the step's velocity, (q - q_prev) / dt up to rounding unless clamped
  bool velocity_limited = false;
  bool acceleration_limited = false;  ///< by the acceleration limit or the braking bound
  bool position_clamped = false;      ///< q clamped into [lower, upper] (v then as clamped)
};

/// The next command of one joint towards the desired state (qd, vd), from the last command
/// (q, v), dt later. In this order the step's velocity is bounded
///  1. by braking: no faster than what still lets the joint meet qd at deceleration
///     `acceleration` (in discrete steps of dt), plus |vd| when qd moves away in the step's
///     direction;
///  2. by |v| <= velocity;
///  3. by |v - v_prev| <= acceleration * dt;
/// and the position is clamped into [lower, upper] (flagged; that one step may then break 3).
/// From a last command within the limits, the command keeps 2 and 3; towards a fixed qd
/// from rest it arrives without passing it.
JointCommand LimitStep(const JointLimit& limit, double q, double v, double qd, double vd, double dt);

/// The per-joint decelerations of a synchronised stop from velocities v[0..n): |v_i| / t_stop,
/// t_stop the longest |v_j| / acceleration_j, so that every joint comes to rest on the same
/// tick, each within its acceleration limit, and the robot stays on its path direction in
/// joint space. decel[i] = 0 for a joint at rest.
void StopDecelerations(const std::vector<JointLimit>& limits, const double* v, int n, double* decel);

/// One tick of a stop: the speed reduced by decel * dt towards zero (the sign kept, never
/// reversed), the position moved by the new velocity and clamped into [lower, upper].
JointCommand StopStep(const JointLimit& limit, double q, double v, double decel, double dt);

}  // namespace sweep::bridge
