#pragma once
// The reachability map of a mobile manipulator's arm (issue 11, base placement): which tool
// positions and approach axes the arm (and the body joints of a legged base) can take with the
// planar base at the origin. Positions are binned in cubes of `cell_m`, approach axes in 64
// directions spread evenly over the sphere; a bin is marked when a sampled configuration puts
// the tool in the cube with its axis within `axis_tolerance_rad` of the bin's direction.
//
// The map is a filter, not a verdict: base placement scores candidate base poses by how many
// consecutive waypoints of a stretch the map says the arm reaches from them, then confirms the
// best few with IK. Built by sampling forward kinematics (about 0.5 s for 400k samples), cached
// on disk under a fingerprint of the robot's kinematics and the map's settings.

#include <cstdint>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/geometry/types.h"
#include "sweep/motion/ik.h"
#include "sweep/robot/robot_model.h"

namespace sweep::motion {

struct ReachabilityConfig {
  double cell_m = 0.05;               ///< position bin edge (m)
  int samples = 400000;               ///< random configurations of the arm and body joints
  double axis_tolerance_rad = 0.4;    ///< a sample marks every direction bin within this of its axis
  int dilate_cells = 1;               ///< then each cell takes its neighbours' bins (a 3x3x3 block per cell)
  unsigned seed = 11;
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

class ReachabilityMap {
 public:
  static constexpr int kDirections = 64;

  ReachabilityMap() = default;
  /// Samples the joints after the planar base (the arm, and base_z/pitch/roll when present)
  /// uniformly within their limits (continuous joints over a full turn), the base at x = y =
  /// yaw = 0. Throws for a model without a planar base. Stops early (fewer samples) on `stop`.
  static ReachabilityMap Build(const robot::RobotModel& model, const ReachabilityConfig& config = {},
                               const StopCondition& stop = {});
  /// The map from `cache_dir`/reach-<fingerprint>.bin when present and valid, else built and
  /// written there (best effort: an unwritable folder only logs). Empty cache_dir: no cache.
  static ReachabilityMap LoadOrBuild(const robot::RobotModel& model, const ReachabilityConfig& config,
                                     const std::string& cache_dir, const StopCondition& stop = {});
  /// The default cache folder: $SWEEP_CACHE_DIR, else $XDG_CACHE_HOME/sweep, else ~/.cache/sweep
  /// ("" when none can be named).
  static std::string DefaultCacheDir();

  /// Whether the arm reaches tool position p_B with approach axis axis_B (unit), both in the
  /// frame of the planar base (after base_yaw).
  bool Reachable(const geometry::Vec3& p_B, const geometry::Vec3& axis_B) const;
  /// The same with the axis given by its DirectionBin() (for loops that rotate once per yaw).
  bool Reachable(const geometry::Vec3& p_B, int direction_bin) const;
  /// The same for a world target with the base at (x, y, yaw).
  bool ReachableFrom(double x, double y, double yaw, const ToolTarget& t) const;

  bool empty() const { return bits_.empty(); }
  /// Largest horizontal distance from the base's vertical axis of a marked cell's far corner (m).
  double reach_radius_m() const { return reach_radius_; }
  /// Marked (cell, direction) bins.
  std::size_t marked_bins() const;
  int samples() const { return samples_; }
  /// CRC-32 over the kinematics (joints, limits, end-effector frame) and the map's settings.
  static std::uint32_t Fingerprint(const robot::RobotModel& model, const ReachabilityConfig& config);
  std::uint32_t fingerprint() const { return fingerprint_; }

  /// A self-describing binary form (magic, version, fingerprint, grid, bits, CRC).
  std::string Serialize() const;
  /// Throws kInvalidArgument naming `what` for anything but Serialize()'s output.
  static ReachabilityMap Deserialize(const std::string& bytes, const std::string& what);

  /// Index of the direction bin nearest to unit vector a.
  static int DirectionBin(const geometry::Vec3& a);
  /// The unit direction of bin b.
  static geometry::Vec3 Direction(int b);

 private:
  geometry::Vec3 origin_ = geometry::Vec3::Zero();  ///< corner of cell (0, 0, 0)
  int nx_ = 0, ny_ = 0, nz_ = 0;
  double cell_ = 0.05;
  double reach_radius_ = 0;
  int samples_ = 0;
  std::uint32_t fingerprint_ = 0;
  std::vector<std::uint64_t> bits_;  ///< per cell, bit b: direction bin b reachable
  long Cell(const geometry::Vec3& p) const;
};

}  // namespace sweep::motion
