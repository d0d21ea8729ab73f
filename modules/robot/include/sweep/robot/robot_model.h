#pragma once
// A serial kinematic chain (root link -> end-effector link) read from URDF, with limits and
// collision spheres. Immutable once built; kinematics.h computes on it through a workspace
// (the model/workspace split of Pinocchio: a call allocates nothing).

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::robot {

/// Largest number of movable joints a chain may have (fixed-size Eigen buffers).
inline constexpr int kMaxDof = 16;

enum class JointType { kRevolute, kPrismatic };

/// One movable joint of the chain. Fixed URDF joints are folded into `X_PJ`.
struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  bool continuous = false;           ///< URDF "continuous": no position limits
  geometry::Iso3 X_PJ = geometry::Iso3::Identity();  ///< joint frame J in the previous
                                     ///< joint's moved frame (or the root link), at q = 0
  geometry::Vec3 axis = geometry::Vec3::UnitZ();     ///< unit axis in J
  double lower = -std::numeric_limits<double>::infinity();  ///< rad or m
  double upper = std::numeric_limits<double>::infinity();   ///< rad or m
  double velocity = 1.0;             ///< rad/s or m/s, > 0
  double acceleration = 5.0;         ///< rad/s^2 or m/s^2, > 0 (from config: URDF has none)
  bool bounded() const { return std::isfinite(lower) && std::isfinite(upper); }
};

/// A collision sphere rigidly attached to the frame after movable joint `body`
/// (`body` = -1: the root link, i.e. the world for a fixed chain).
struct CollisionSphere {
  int body = -1;
  geometry::Vec3 center = geometry::Vec3::Zero();  ///< in the body frame, m
  double radius = 0.0;                             ///< m
  std::string link;                                ///< URDF link it came from
};

/// Options for reading a URDF.
struct RobotModelConfig {
  std::string root_link;             ///< empty: the URDF's root link
  std::string ee_link;               ///< empty: "probe_tip" if present, else the unique deepest leaf
  double default_velocity = 1.0;     ///< used where the URDF gives velocity 0 or none (rad/s, m/s)
  double default_acceleration = 5.0; ///< the URDF has no acceleration limits (rad/s^2, m/s^2)
  double max_sphere_radius_m = 0.08; ///< boxes, cylinders and meshes are covered by spheres of at most this
  /// A moving body without usable collision geometry gets a capsule of this radius along the
  /// chain to the next joint (0: none).
  double fallback_link_radius_m = 0.05;
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

/// The body of a legged base moving on its legs (docs/formats.md#trajectory): height, pitch and roll
/// as three more base joints after base_yaw. The body frame is Trans(x, y, h + z) Rz(yaw)
/// Ry(pitch) Rx(roll), h the pivot height above the floor (the trunk's centre at the nominal
/// stance); links standing on the floor (feet, legs) stay with the yaw frame.
struct BodyDofConfig {
  double pivot_height_m = 0.5;       ///< h: the default robot's trunk centre
  double z_min_m = -0.12, z_max_m = 0.12;          ///< base_z: offset from the nominal height
  double pitch_min_rad = -0.35, pitch_max_rad = 0.35;
  double roll_min_rad = -0.2, roll_max_rad = 0.2;
  double velocity_z = 0.2;           ///< m/s
  double velocity_angular = 0.5;     ///< rad/s, pitch and roll
  double ground_height_m = 0.05;     ///< links with a sphere this close to z = 0 stand on the floor
  /// Every problem at once; empty when valid.
  std::vector<std::string> Validate() const;
};

/// A serial chain from a root link to an end-effector link (URDF frames; the end effector's +z
/// is the tool's approach axis, docs/formats.md#trajectory).
class RobotModel {
 public:
  RobotModel() = default;

  /// Reads a URDF file. Throws sweep::Error(kInvalidArgument) naming the file for unreadable or
  /// non-URDF input, an unknown root/ee link, a root that is not an ancestor of the ee, an
  /// unsupported joint in the chain (floating, planar, mimic) or more than kMaxDof joints.
  static RobotModel FromUrdfFile(const std::string& path, const RobotModelConfig& config = {});
  /// The same from URDF text; `what` names the source in errors.
  static RobotModel FromUrdfString(const std::string& xml, const RobotModelConfig& config = {},
                                   const std::string& what = "URDF string");

  /// Inserts base_x, base_y (prismatic along the root's x, y) and base_yaw (revolute about z)
  /// in front of the chain (docs/formats.md#trajectory, --planar-base), with the URDF's root
  /// `mount_height_m` above the base frame (an arm on a cart or a trunk: 0 puts it on the floor).
  /// Throws when the model already has a planar base, would exceed kMaxDof joints, or the
  /// mount height is not in [0, 3] m.
  void AddPlanarBase(double velocity_xy = 0.5, double velocity_yaw = 1.0,
                     double range_xy_m = 100.0, double mount_height_m = 0.0);

  /// Inserts base_z, base_pitch, base_roll after the planar base (BodyDofConfig). Throws when
  /// the model has no planar base, already has body joints, the config is invalid or the
  /// model would exceed kMaxDof joints. At zero body joints the kinematics are unchanged.
  void AddBodyDofs(const BodyDofConfig& config = {});
  /// True when joints 3..5 are base_z, base_pitch, base_roll (added by AddBodyDofs).
  bool has_body_dofs() const { return body_dofs_; }
  /// Number of base joints before the arm: 0, 3 (planar) or 6 (planar with body).
  int base_joints() const { return planar_base_ ? (body_dofs_ ? 6 : 3) : 0; }

  /// Appends a collision sphere (from config rather than the URDF).
  void AddCollisionSphere(const CollisionSphere& s);

  int num_joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<Joint>& joints() const { return joints_; }
  const Joint& joint(int i) const { return joints_[static_cast<std::size_t>(i)]; }
  std::vector<std::string> joint_names() const;
  /// Index of the named joint, -1 if absent.
  int JointIndex(const std::string& name) const;
  /// End-effector frame E in the last movable joint's moved frame.
  const geometry::Iso3& X_LE() const { return X_LE_; }
  /// True when joints 0..2 are a planar base: prismatic x, prismatic y, revolute z
  /// (named in the URDF or added by AddPlanarBase).
  bool has_planar_base() const { return planar_base_; }
  const std::string& name() const { return name_; }
  const std::string& root_link() const { return root_link_; }
  const std::string& ee_link() const { return ee_link_; }
  const std::vector<CollisionSphere>& collision_spheres() const { return spheres_; }
  /// Number of URDF collision elements that could not be turned into spheres (meshes).
  int skipped_collision_meshes() const { return skipped_meshes_; }
  /// Middle of each bounded joint's range, 0 for unbounded ones.
  Eigen::VectorXd MidConfiguration() const;
  /// Clamps into [lower, upper] (a no-op on unbounded joints).
  void Clamp(double* q) const;

 private:
  friend class RobotModelBuilder;
  std::string name_, root_link_, ee_link_;
  std::vector<Joint> joints_;
  geometry::Iso3 X_LE_ = geometry::Iso3::Identity();
  std::vector<CollisionSphere> spheres_;
  bool planar_base_ = false;
  bool body_dofs_ = false;
  int skipped_meshes_ = 0;
  void DetectPlanarBase();
};

}  // namespace sweep::robot
