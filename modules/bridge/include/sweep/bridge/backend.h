#pragma once
// The robot behind the bridge (docs/design.md#layers: bridge/). One interface for the kinematic
// simulator (here) and for a real robot (the ros2 backend in daemon/bridge, over DDS): the
// streaming loop reads the measured joint state and writes one command per period.

#include <array>
#include <cstdint>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "sweep/robot/robot_model.h"

namespace sweep::bridge {

/// Measured joint state in the backend's joint order. Fixed-size so the loop never allocates.
struct JointStateSample {
  std::int64_t stamp_ns = 0;  ///< steady clock when measured (sim: the sim clock), ns
  int n = 0;                  ///< number of joints used in the arrays
  std::array<double, robot::kMaxDof> position{};  ///< rad or m
  std::array<double, robot::kMaxDof> velocity{};  ///< rad/s or m/s
};

/// One joint command, held by the robot for one period (`dt_s` of robot time).
struct JointCommandSample {
  std::int64_t stamp_ns = 0;  ///< steady clock when sent, ns
  std::uint64_t seq = 0;      ///< 0, 1, 2, ... within one execution
  double dt_s = 0;            ///< robot time this command stands for (period x time scale), s
  int n = 0;
  std::array<double, robot::kMaxDof> position{};      ///< rad or m, within the position limits
  std::array<double, robot::kMaxDof> velocity{};      ///< rad/s or m/s, within the velocity limits
  std::array<double, robot::kMaxDof> acceleration{};  ///< rad/s^2 or m/s^2 (the step's)
  /// An immediate hold (e-stop, lost state, a fault): stay at `position` now; a backend whose
  /// joints take velocities (a mobile base's cmd_vel) sends zero velocity.
  bool hold = false;
};

/// A robot the bridge streams to. Read and Write are called from the loop's thread at the loop
/// rate and must not block for long or allocate; an implementation documents whether other
/// threads may call it too (SimBackend: yes).
class RobotBackend {
 public:
  virtual ~RobotBackend() = default;
  /// "sim", "ros2", ...
  virtual std::string_view name() const = 0;
  /// Joint names in the order of the samples' arrays.
  virtual const std::vector<std::string>& joint_names() const = 0;
  /// The latest measured state. False when none is available (a driver that went silent);
  /// `out` is then unchanged.
  virtual bool Read(JointStateSample& out) = 0;
  /// Sends one command.
  virtual void Write(const JointCommandSample& cmd) = 0;
  /// How many times faster than real time the robot's clock runs (only a simulator can: 1
  /// for real robots). The loop advances trajectory time by time_scale() x period per tick.
  virtual double time_scale() const { return 1.0; }
  /// Why the latest failed Read failed, naming the silent source (a topic, a driver): for messages.
  virtual std::string Diagnose() const { return "no joint state"; }
  /// Called about every 10 ms while no execution runs (from another thread than Read/Write's
  /// loop): a backend may repeat its stop there (the ros2 backend's zero cmd_vel).
  virtual void Idle() {}
};

/// Options of the kinematic simulator.
struct SimBackendOptions {
  double time_constant_s = 0.02;  ///< first-order tracking lag of every joint, s (> 0)
  double position_noise = 0.0;    ///< std dev of the Gaussian measurement noise, rad or m (>= 0)
  std::uint64_t seed = 1;         ///< seed of the noise generator
  int latency_periods = 0;        ///< commands take effect this many Writes late (0..kMaxLatency)
  double time_scale = 1.0;        ///< the sim runs this many times faster than real time (>= 1)
  std::vector<double> initial_q;  ///< start state in model joint order; empty: 0 clamped into limits
  static constexpr int kMaxLatency = 64;
  /// Every problem at once; empty when valid. `num_joints` checks initial_q's size (-1: skip).
  std::vector<std::string> Validate(int num_joints = -1) const;
};

/// A kinematic simulator: each joint follows its commanded position through a first-order lag,
///   dq/dt = (q_cmd - q) / tau,   integrated exactly over each command's dt_s:
///   q <- q_cmd + (q - q_cmd) exp(-dt/tau),
/// with the command applied `latency_periods` Writes late and Gaussian noise added to the
/// measured position, so the performed path differs from the planned one as on a real robot.
/// The true state stays within the position limits. Thread-safe (one internal mutex).
class SimBackend final : public RobotBackend {
 public:
  /// Throws sweep::Error(kInvalidArgument) listing every problem of `options`.
  SimBackend(const robot::RobotModel& model, SimBackendOptions options = {});

  std::string_view name() const override { return "sim"; }
  const std::vector<std::string>& joint_names() const override { return names_; }
  bool Read(JointStateSample& out) override;
  void Write(const JointCommandSample& cmd) override;
  double time_scale() const override { return options_.time_scale; }

  /// Puts the robot at rest at `q` (model joint order) and forgets queued commands.
  /// Throws when the size is wrong or a value is not finite.
  void Reset(const std::vector<double>& q);
  /// The true (noise-free) position of joint i.
  double true_position(int i) const;
  /// Sim time: the sum of the dt_s of all applied Writes, s.
  double sim_time_s() const;
  std::uint64_t writes() const;
  const SimBackendOptions& options() const { return options_; }

 private:
  struct Queued {
    std::array<double, robot::kMaxDof> q{};
  };
  mutable std::mutex mu_;
  SimBackendOptions options_;
  std::vector<std::string> names_;
  int n_ = 0;
  std::array<double, robot::kMaxDof> lower_{}, upper_{};
  std::array<double, robot::kMaxDof> q_{}, v_{};
  std::array<Queued, SimBackendOptions::kMaxLatency + 1> queue_{};  ///< ring of pending commands
  int queue_head_ = 0, queued_ = 0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  double sim_time_s_ = 0;
  std::uint64_t writes_ = 0;
};

}  // namespace sweep::bridge
