#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "sweep/bridge/backend.h"
#include "sweep/core/check.h"

namespace sweep::bridge {

std::vector<std::string> SimBackendOptions::Validate(int num_joints) const {
  std::vector<std::string> p;
  if (!(time_constant_s > 0) || !std::isfinite(time_constant_s))
    p.push_back(fmt::format("sim.time_constant_s must be > 0, got {}", time_constant_s));
  if (!(position_noise >= 0) || !std::isfinite(position_noise))
    p.push_back(fmt::format("sim.position_noise must be >= 0, got {}", position_noise));
  if (latency_periods < 0 || latency_periods > kMaxLatency)
    p.push_back(fmt::format("sim.latency_periods must be in [0, {}], got {}", kMaxLatency,
                            latency_periods));
  if (!(time_scale >= 1) || !std::isfinite(time_scale))
    p.push_back(fmt::format("sim.time_scale must be >= 1, got {}", time_scale));
  if (num_joints >= 0 && !initial_q.empty() &&
      initial_q.size() != static_cast<std::size_t>(num_joints))
    p.push_back(fmt::format("sim.initial_q has {} values, the robot has {} joints",
                            initial_q.size(), num_joints));
  for (std::size_t i = 0; i < initial_q.size(); ++i)
    if (!std::isfinite(initial_q[i]))
      p.push_back(fmt::format("sim.initial_q[{}] is not finite", i));
  return p;
}

namespace {
std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : "; ") + x;
  return s;
}
}  // namespace

SimBackend::SimBackend(const robot::RobotModel& model, SimBackendOptions options)
    : options_(std::move(options)), names_(model.joint_names()), n_(model.num_joints()),
      rng_(options_.seed) {
  SWEEP_THROW_UNLESS(n_ > 0, "sim backend: robot '{}' has no movable joints", model.name());
  SWEEP_THROW_UNLESS(n_ <= robot::kMaxDof, "sim backend: {} joints exceed kMaxDof = {}", n_,
                     robot::kMaxDof);
  const auto problems = options_.Validate(n_);
  SWEEP_THROW_UNLESS(problems.empty(), "invalid sim backend options: {}", Join(problems));
  for (int i = 0; i < n_; ++i) {
    lower_[i] = model.joint(i).lower;
    upper_[i] = model.joint(i).upper;
  }
  std::vector<double> q0 = options_.initial_q;
  if (q0.empty()) q0.assign(static_cast<std::size_t>(n_), 0.0);
  for (int i = 0; i < n_; ++i) q0[i] = std::clamp(q0[i], lower_[i], upper_[i]);
  Reset(q0);
}

void SimBackend::Reset(const std::vector<double>& q) {
  SWEEP_THROW_UNLESS(q.size() == static_cast<std::size_t>(n_),
                     "sim reset: {} values for {} joints", q.size(), n_);
  for (std::size_t i = 0; i < q.size(); ++i)
    SWEEP_THROW_UNLESS(std::isfinite(q[i]), "sim reset: q[{}] = {} is not finite", i, q[i]);
  std::lock_guard lock(mu_);
  for (int i = 0; i < n_; ++i) {
    q_[i] = std::clamp(q[static_cast<std::size_t>(i)], lower_[i], upper_[i]);
    v_[i] = 0;
  }
  queue_head_ = 0;
  queued_ = 0;
}

bool SimBackend::Read(JointStateSample& out) {
  std::lock_guard lock(mu_);
  out.n = n_;
  out.stamp_ns = static_cast<std::int64_t>(std::llround(sim_time_s_ * 1e9));
  for (int i = 0; i < n_; ++i) {
    double noise = options_.position_noise > 0 ? options_.position_noise * noise_(rng_) : 0.0;
    out.position[i] = q_[i] + noise;
    out.velocity[i] = v_[i];
  }
  return true;
}

void SimBackend::Write(const JointCommandSample& cmd) {
  SWEEP_CHECK(cmd.n == n_);
  std::lock_guard lock(mu_);
  // Queue the command; the one `latency_periods` Writes old takes effect now.
  const int cap = SimBackendOptions::kMaxLatency + 1;
  const int tail = (queue_head_ + queued_) % cap;
  for (int i = 0; i < n_; ++i) queue_[tail].q[i] = cmd.position[i];
  ++queued_;
  const double dt = cmd.dt_s > 0 ? cmd.dt_s : 0.0;
  ++writes_;
  sim_time_s_ += dt;
  if (queued_ <= options_.latency_periods) {
    // Nothing has arrived yet: the joints stay where they are (at rest).
    for (int i = 0; i < n_; ++i) v_[i] = 0;
    return;
  }
  const Queued& applied = queue_[queue_head_];
  const double decay = std::exp(-dt / options_.time_constant_s);
  for (int i = 0; i < n_; ++i) {
    const double target = applied.q[i];
    const double q_new = std::clamp(target + (q_[i] - target) * decay, lower_[i], upper_[i]);
    v_[i] = dt > 0 ? (q_new - q_[i]) / dt : 0.0;
    q_[i] = q_new;
  }
  queue_head_ = (queue_head_ + 1) % cap;
  --queued_;
}

double SimBackend::true_position(int i) const {
  SWEEP_CHECK(i >= 0 && i < n_);
  std::lock_guard lock(mu_);
  return q_[i];
}

double SimBackend::sim_time_s() const {
  std::lock_guard lock(mu_);
  return sim_time_s_;
}

std::uint64_t SimBackend::writes() const {
  std::lock_guard lock(mu_);
  return writes_;
}

}  // namespace sweep::bridge
