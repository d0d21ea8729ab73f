#pragma once
// Whole-body trajectory for one or several surfaces' coverage paths (paper section II-C):
// one-step IK per waypoint with base re-placement, optionally refined by trajectory
// optimisation, with transits between surfaces; and the sweep.trajectory.v1 JSON form
// (docs/formats.md#trajectory).

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sweep/core/cancel.h"
#include "sweep/core/expected.h"
#include "sweep/geometry/types.h"
#include "sweep/motion/clearance.h"
#include "sweep/motion/distance_field.h"
#include "sweep/motion/reachability.h"
#include "sweep/motion/trajectory.h"
#include "sweep/motion/transit.h"
#include "sweep/contracts/trajectory.h"
#include "sweep/planner/formats.h"
#include "sweep/robot/robot_model.h"

namespace sweep::planner {

struct TrajectoryOptions {
  std::string mode = "onestep";    ///< "onestep" (paper eq. 10-11) or "trajopt" (eq. 12-14)
  double dt = 0.0;                 ///< s between waypoints, [0, 60]; 0: path spacing / tool_speed
  double tool_speed = 0.05;        ///< m/s along the path when dt = 0
  bool planar_base = false;        ///< the model must then have a planar base
  std::string ee;                  ///< must equal the model's ee link when given
  bool ignore_last_joint = false;  ///< keep the wrist roll fixed (the paper's 5-DoF arm)
  /// Start configuration (size n); empty: the model's mid configuration, base at the origin,
  /// and the trajectory begins at the first waypoint. When given, the trajectory begins here.
  std::vector<double> q_start;
  /// The tool's axis at a waypoint is the path's normals averaged over this much path (m) on
  /// either side (scanned surfaces have noisy normals, flipped where a mesh folds); the
  /// errors and `reached` are judged against that axis. 0: the raw normals.
  double normal_smoothing_m = 0.05;
  /// Work bound (estimated before it is done): the paths' waypoints together. Each costs an IK
  /// solve and a clearance query (about 1 ms); more is refused, the count and the bound named.
  long max_waypoints = 100000;
  double position_tolerance_m = 1e-4;                   ///< reached: pos_err <= this
  double angle_tolerance_rad = 1.7453292519943295e-3;   ///< and ang_err <= this (0.1 deg)
  /// A step between consecutive waypoints larger than this in any joint (rad, m; 10 degrees,
  /// docs/formats.md#obstacle-scene), or a base re-placement, becomes a smooth transfer (waypoint -1;
  /// marked `why: reconfigure` when the base stays).
  double max_joint_step = 0.17453292519943295;
  /// The scene the robot must not touch (docs/formats.md#obstacle-scene). With one, every point
  /// carries its clearance, IK keeps clearance_margin_m where the task leaves room, no point
  /// is commanded inside the scene (such a waypoint is held at the last free configuration
  /// and reported unreached), and transfers are collision-free (OMPL). Null: no clearance, and
  /// only the robot's own bodies are kept apart (waypoints, steps, transfers, start).
  std::shared_ptr<const motion::DistanceField> scene;
  double clearance_margin_m = 0.03;
  /// With a scene and a planar base: base moves are planned in SE(2) on the floor with the arm
  /// carried (motion::PlanBaseTransit), the joint space (transit) where that finds no path.
  bool base_planner = true;
  motion::ClearanceConfig clearance;          ///< which links may touch the scene
  motion::CollisionFreeTransitConfig transit; ///< planner and budget per transfer
  double transit_budget_s = 30;               ///< all transfers of one call together
  /// Base re-placement searches base poses on the arm's reachability map (robots with a planar
  /// base). `reachability` when given, else built (or read from reach_cache_dir, "" for no
  /// cache) with reach_config; reach_map = false: the facing heuristic alone.
  bool reach_map = true;
  std::shared_ptr<const motion::ReachabilityMap> reachability;
  motion::ReachabilityConfig reach_config;
  std::string reach_cache_dir = motion::ReachabilityMap::DefaultCacheDir();
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

/// One surface's coverage path: points p on the surface with unit normals n (out of the
/// material); the tool tip goes to p + standoff n with its approach axis along -n.
/// `lifts`: waypoints the tool lifts off the surface before (a surface of several pieces,
/// sweep.path.v1 "lifts"; increasing, each in [1, size)): the robot reaches each by a
/// transfer (its points marked `why: lift`), and normals are not smoothed across it.
struct PathInput {
  std::string surface;
  std::vector<geometry::Vec3> p, n;
  double standoff = 0;
  std::vector<std::size_t> lifts;
};

/// Plans the whole-body trajectory over `paths` in order, joined by transits (waypoint -1,
/// surface ""). Waypoints that cannot be reached stay in the result with reached = false.
/// Throws sweep::Error (kInvalidArgument) for bad options or paths (empty, NaN, zero normals,
/// a start configuration outside the limits). Returns kCancelled / kTimeLimit when `stop` fires.
/// `progress` receives fractions in [0, 1].
Expected<motion::Trajectory> PlanTrajectory(const robot::RobotModel& model,
                                            const std::vector<PathInput>& paths,
                                            const TrajectoryOptions& options,
                                            const StopCondition& stop,
                                            const std::function<void(double)>& progress = {});

/// Points every `spacing` (m) or closer over the triangles of `mesh` (vertices included).
std::vector<geometry::Vec3> SampleMeshSurface(const geometry::TriangleMesh& mesh, double spacing);

/// The scene the robot must not touch, from a file (docs/formats.md#obstacle-scene): a point cloud
/// (`.pcd`, `.ply` without faces; NaN points dropped) or a mesh (`.obj`, `.stl`, `.ply` with
/// faces; sampled at half the field's voxel), as a distance field. Throws sweep::Error
/// (kInvalidArgument) naming the file.
std::shared_ptr<const motion::DistanceField> LoadScene(const std::string& path,
                                                       const motion::DistanceFieldConfig& config = {});
/// The same from points already in memory (a stored scan's cloud).
std::shared_ptr<const motion::DistanceField> SceneFromPoints(const std::vector<geometry::Vec3>& points,
                                                             const motion::DistanceFieldConfig& config = {});

/// sweep.trajectory.v1 (docs/formats.md#trajectory), from contracts.
using contracts::ToJson;
using contracts::TrajectoryFromJson;
/// Reads a sweep.path.v1 document (docs/formats.md#path); throws naming the bad field.
PathInput PathInputFromJson(const Json& path_v1);

/// The number of waypoint points (waypoint >= 0) with reached = false.
int CountUnreached(const motion::Trajectory& trajectory);
/// One line for people: how many waypoints were missed, and the first one with its `why`.
std::string DescribeUnreached(const motion::Trajectory& trajectory);

}  // namespace sweep::planner
