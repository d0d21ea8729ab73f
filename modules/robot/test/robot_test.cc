#include <chrono>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <regex>
#include <sstream>

#include "sweep/core/check.h"
#include "sweep/geometry/mesh_io.h"
#include "sweep/robot/kinematics.h"
#include "sweep/robot/load.h"
#include "sweep/robot/robot_model.h"

namespace sweep::robot {
namespace {

using geometry::Iso3;
using geometry::Vec3;

const std::string kVendor = std::string(SWEEP_TEST_DATA) +
                            "/robots/kortex_description/arms/gen3/6dof/urdf/"
                            "GEN3-6DOF_NO-VISION_URDF_ARM_V01.urdf";
const std::string kDefault = std::string(SWEEP_SOURCE_DIR) + "/config/robots/quadruped_gen3.urdf";

RobotModelConfig Cfg(const std::string& root, const std::string& ee) {
  RobotModelConfig c;
  c.root_link = root;
  c.ee_link = ee;
  return c;
}

#define REQUIRE_VENDOR()                                                   \
  ASSERT_TRUE(std::filesystem::exists(kVendor)) << "test data missing: " << kVendor

Eigen::VectorXd RandomQ(const RobotModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.num_joints());
  for (int i = 0; i < m.num_joints(); ++i) {
    const Joint& j = m.joint(i);
    const double lo = j.bounded() ? std::max(j.lower, -3.0) : -M_PI;
    const double hi = j.bounded() ? std::min(j.upper, 3.0) : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// Independent forward kinematics of the vendor Gen3 6-DoF: 4x4 products of the numbers in
// the vendor file (origin xyz, rpy; then a rotation about z by q).
Eigen::Matrix4d Rpy(double x, double y, double z, double r, double p, double yaw) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(yaw), sy = std::sin(yaw);
  T(0, 0) = cy * cp; T(0, 1) = cy * sp * sr - sy * cr; T(0, 2) = cy * sp * cr + sy * sr;
  T(1, 0) = sy * cp; T(1, 1) = sy * sp * sr + cy * cr; T(1, 2) = sy * sp * cr - cy * sr;
  T(2, 0) = -sp;     T(2, 1) = cp * sr;                T(2, 2) = cp * cr;
  T(0, 3) = x; T(1, 3) = y; T(2, 3) = z;
  return T;
}
Eigen::Matrix4d VendorFk(const Eigen::VectorXd& q) {
  const double o[6][6] = {{0, 0, 0.15643, -3.1416, 0, 0},
                          {0, 0.005375, -0.12838, 1.5708, 0, 0},
                          {0, -0.41, 0, 3.1416, 0, 0},
                          {0, 0.20843, -0.006375, 1.5708, 0, 0},
                          {0, -0.00017505, -0.10593, -1.5708, 0, 0},
                          {0, 0.10593, -0.00017505, 1.5708, 0, 0}};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 6; ++i) T = T * Rpy(o[i][0], o[i][1], o[i][2], o[i][3], o[i][4], o[i][5]) *
                                  Rpy(0, 0, 0, 0, 0, q[i]);
  return T * Rpy(0, 0, -0.061525, 3.1416, 0, -3.1416);
}


// An independent forward kinematics straight from the URDF text (regular expressions, 4x4
// matrices, Eigen::AngleAxis), sharing nothing with urdfdom or kinematics.cc. Walks from
// `tip` up to `root` and multiplies origin * motion for every joint on the way.
struct TextJoint {
  std::string type, parent, child;
  Eigen::Matrix4d origin = Eigen::Matrix4d::Identity();
  Vec3 axis = Vec3::UnitX();
};
Vec3 Triple(const std::string& s) {
  std::istringstream in(s);
  Vec3 v;
  in >> v.x() >> v.y() >> v.z();
  return v;
}
std::map<std::string, TextJoint> ReadJointsByChild(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  std::map<std::string, TextJoint> out;
  const std::regex joint_re(R"re(<joint\s+name="[^"]*"\s+type="([a-z]+)"\s*>([\s\S]*?)</joint>)re");
  for (std::sregex_iterator it(text.begin(), text.end(), joint_re), end; it != end; ++it) {
    TextJoint j;
    j.type = (*it)[1];
    const std::string body = (*it)[2];
    std::smatch m;
    std::regex_search(body, m, std::regex(R"re(<parent\s+link="([^"]+)")re"));
    j.parent = m[1];
    std::regex_search(body, m, std::regex(R"re(<child\s+link="([^"]+)")re"));
    j.child = m[1];
    Vec3 xyz = Vec3::Zero(), rpy = Vec3::Zero();
    if (std::regex_search(body, m, std::regex(R"re(<origin[^>]*xyz="([^"]+)")re"))) xyz = Triple(m[1]);
    if (std::regex_search(body, m, std::regex(R"re(<origin[^>]*rpy="([^"]+)")re"))) rpy = Triple(m[1]);
    if (std::regex_search(body, m, std::regex(R"re(<axis\s+xyz="([^"]+)")re"))) j.axis = Triple(m[1]);
    j.origin.block<3, 3>(0, 0) = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) *
                                  Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                                  Eigen::AngleAxisd(rpy.x(), Vec3::UnitX())).toRotationMatrix();
    j.origin.block<3, 1>(0, 3) = xyz;
    out[j.child] = j;
  }
  return out;
}
/// q holds the movable joints from root to tip.
Eigen::Matrix4d TextFk(const std::map<std::string, TextJoint>& joints, const std::string& root,
                       const std::string& tip, const Eigen::VectorXd& q) {
  std::vector<const TextJoint*> chain;
  for (std::string l = tip; l != root;) {
    const TextJoint& j = joints.at(l);
    chain.insert(chain.begin(), &j);
    l = j.parent;
  }
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  int i = 0;
  for (const TextJoint* j : chain) {
    T = T * j->origin;
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    if (j->type == "revolute" || j->type == "continuous") {
      M.block<3, 3>(0, 0) = Eigen::AngleAxisd(q[i++], j->axis.normalized()).toRotationMatrix();
    } else if (j->type == "prismatic") {
      M.block<3, 1>(0, 3) = q[i++] * j->axis.normalized();
    }
    T = T * M;
  }
  return T;
}

struct VendorChain {
  std::string file, root, tip;
  int dof;
};
std::vector<VendorChain> VendorChains() {
  const std::string d = std::string(SWEEP_TEST_DATA) + "/robots/";
  return {{kVendor, "base_link", "end_effector_link", 6},
          {d + "kortex_description/arms/gen3/7dof/urdf/GEN3-7DOF-NOVISION_FOR_URDF_ARM_V12.urdf",
           "base_link", "end_effector_link", 7},
          {d + "anymal_c_simple_description/urdf/anymal.urdf", "base", "LF_FOOT", 3},
          {d + "anymal_c_simple_description/urdf/anymal.urdf", "base", "RH_FOOT", 3}};
}

::testing::AssertionResult JacobianMatchesFd(const RobotModel& m, const Eigen::VectorXd& q) {
  KinematicsWorkspace ws(m);
  ForwardKinematics(m, q, ws);
  ComputeJacobian(m, ws);
  const Iso3 X0 = ws.X_WE;
  const double h = 1e-6;
  for (int i = 0; i < m.num_joints(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Iso3 Xp = EndEffectorPose(m, qp), Xm = EndEffectorPose(m, qm);
    const Vec3 v = (Xp.translation() - Xm.translation()) / (2 * h);
    // Angular velocity from dR R^T (skew part).
    const Eigen::Matrix3d W = (Xp.linear() - Xm.linear()) / (2 * h) * X0.linear().transpose();
    const Vec3 w(W(2, 1), W(0, 2), W(1, 0));
    const double e = std::max((v - ws.J.block<3, 1>(0, i)).norm(), (w - ws.J.block<3, 1>(3, i)).norm());
    if (e > 1e-6)
      return ::testing::AssertionFailure() << "column " << i << " (" << m.joint(i).name
                                           << ") differs by " << e;
  }
  return ::testing::AssertionSuccess();
}

TEST(RobotModel, VendorChainAndLimits) {
  REQUIRE_VENDOR();
  const RobotModel m = RobotModel::FromUrdfFile(kVendor, Cfg("", "end_effector_link"));
  ASSERT_EQ(m.num_joints(), 6);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"joint_1", "joint_2", "joint_3", "joint_4",
                                                       "joint_5", "joint_6"}));
  EXPECT_TRUE(m.joint(0).continuous);
  EXPECT_FALSE(m.joint(0).bounded());
  EXPECT_DOUBLE_EQ(m.joint(1).lower, -2.24);
  EXPECT_DOUBLE_EQ(m.joint(2).upper, 2.57);
  EXPECT_DOUBLE_EQ(m.joint(3).velocity, 1.2218);
  EXPECT_FALSE(m.has_planar_base());
  EXPECT_EQ(m.skipped_collision_meshes(), 7);  // vendor collision geometry is meshes only
}

TEST(Kinematics, VendorFkMatchesIndependentProduct) {
  REQUIRE_VENDOR();
  const RobotModel m = RobotModel::FromUrdfFile(kVendor, Cfg("", "end_effector_link"));
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = RandomQ(m, rng);
    const Eigen::Matrix4d ref = VendorFk(q);
    const Eigen::Matrix4d got = EndEffectorPose(m, q).matrix();
    ASSERT_LT((ref - got).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

TEST(Kinematics, VendorUrdfsMatchAnIndependentTextParser) {
  int checked = 0;
  std::mt19937 rng(5);
  for (const auto& c : VendorChains()) {
    if (!std::filesystem::exists(c.file)) continue;  // counted below: every chain must be there
    const RobotModel m = RobotModel::FromUrdfFile(c.file, Cfg(c.root, c.tip));
    ASSERT_EQ(m.num_joints(), c.dof) << c.file;
    const auto joints = ReadJointsByChild(c.file);
    for (int trial = 0; trial < 100; ++trial) {
      const Eigen::VectorXd q = RandomQ(m, rng);
      const Eigen::Matrix4d ref = TextFk(joints, c.root, c.tip, q);
      const Eigen::Matrix4d got = EndEffectorPose(m, q).matrix();
      ASSERT_LT((ref - got).cwiseAbs().maxCoeff(), 1e-9) << c.file << " " << c.tip << " trial " << trial;
    }
    for (int trial = 0; trial < 20; ++trial) EXPECT_TRUE(JacobianMatchesFd(m, RandomQ(m, rng))) << c.tip;
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(VendorChains().size())) << "vendor URDFs missing under " << SWEEP_TEST_DATA;
}

TEST(DefaultRobot, MatchesTheIndependentTextParser) {
  const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  const auto joints = ReadJointsByChild(kDefault);
  std::mt19937 rng(6);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd q = RandomQ(m, rng);
    ASSERT_LT((TextFk(joints, "world", "probe_tip", q) - EndEffectorPose(m, q).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(2);
  std::vector<RobotModel> models = {RobotModel::FromUrdfFile(kDefault)};
  if (std::filesystem::exists(kVendor)) {
    models.push_back(RobotModel::FromUrdfFile(kVendor, Cfg("", "end_effector_link")));
    models.push_back(models.back());
    models.back().AddPlanarBase();
  }
  for (const auto& m : models)
    for (int trial = 0; trial < 50; ++trial) EXPECT_TRUE(JacobianMatchesFd(m, RandomQ(m, rng)));
}

TEST(Kinematics, PointJacobianMatchesFiniteDifferences) {
  const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  std::mt19937 rng(3);
  ASSERT_FALSE(m.collision_spheres().empty());
  KinematicsWorkspace ws(m), wsp(m), wsm(m);
  Jacobian J;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomQ(m, rng);
    ForwardKinematics(m, q, ws);
    for (const auto& s : m.collision_spheres()) {
      PointJacobian(m, ws, s.body, SphereCenter(m, ws, s), J);
      for (int i = 0; i < m.num_joints(); ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += 1e-6;
        qm[i] -= 1e-6;
        ForwardKinematics(m, qp, wsp);
        ForwardKinematics(m, qm, wsm);
        const Vec3 v = (SphereCenter(m, wsp, s) - SphereCenter(m, wsm, s)) / 2e-6;
        ASSERT_LT((v - J.block<3, 1>(0, i)).norm(), 1e-6) << s.link << " joint " << i;
      }
    }
  }
}

TEST(DefaultRobot, ArmAgreesWithVendorUrdf) {
  REQUIRE_VENDOR();
  const RobotModel vendor = RobotModel::FromUrdfFile(kVendor, Cfg("", "end_effector_link"));
  const RobotModel arm =
      RobotModel::FromUrdfFile(kDefault, Cfg("arm_base_link", "end_effector_link"));
  const RobotModel whole = RobotModel::FromUrdfFile(kDefault, Cfg("", "end_effector_link"));
  ASSERT_EQ(arm.num_joints(), 6);
  ASSERT_EQ(whole.num_joints(), 9);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = RandomQ(vendor, rng);
    const Iso3 ref = EndEffectorPose(vendor, q);
    EXPECT_LT((EndEffectorPose(arm, q).matrix() - ref.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    // Whole body: the arm's pose composed with the base pose and the fixed mount.
    Eigen::VectorXd qw(9);
    const double x = 0.3 * trial - 2, y = 1.0 - 0.01 * trial, yaw = 0.05 * trial;
    qw << x, y, yaw, q;
    Iso3 X_WM = Iso3::Identity();
    X_WM.translate(Vec3(x, y, 0)).rotate(Eigen::AngleAxisd(yaw, Vec3::UnitZ()))
        .translate(Vec3(0.25, 0, 0.6));
    EXPECT_LT(((X_WM * ref).matrix() - EndEffectorPose(whole, qw).matrix()).cwiseAbs().maxCoeff(),
              1e-9);
  }
}

TEST(DefaultRobot, PlanarBaseProbeAndCollision) {
  const RobotModel m = RobotModel::FromUrdfFile(kDefault);
  EXPECT_EQ(m.ee_link(), "probe_tip");
  EXPECT_TRUE(m.has_planar_base());
  EXPECT_EQ(m.joint_names()[0], "base_x");
  EXPECT_EQ(m.joint_names()[2], "base_yaw");
  EXPECT_EQ(m.skipped_collision_meshes(), 0);
  // Probe tip is 0.10 m along the flange's +z.
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const RobotModel flange = RobotModel::FromUrdfFile(kDefault, Cfg("", "end_effector_link"));
  const Iso3 X_F = EndEffectorPose(flange, q), X_T = EndEffectorPose(m, q);
  EXPECT_LT((X_T.translation() - X_F.translation() - 0.10 * X_F.linear().col(2)).norm(), 1e-12);
  // The trunk box (0.8 x 0.3 x 0.2 at 0.5 m) is covered: its corners lie inside some sphere.
  KinematicsWorkspace ws(m);
  ForwardKinematics(m, q, ws);
  for (double sx : {-0.4, 0.4})
    for (double sy : {-0.15, 0.15})
      for (double sz : {0.4, 0.6}) {
        bool inside = false;
        for (const auto& s : m.collision_spheres())
          inside |= s.link == "body" && (SphereCenter(m, ws, s) - Vec3(sx, sy, sz)).norm() <= s.radius + 1e-12;
        EXPECT_TRUE(inside) << sx << " " << sy << " " << sz;
      }
}

TEST(RobotModel, AddPlanarBase) {
  REQUIRE_VENDOR();
  RobotModel m = RobotModel::FromUrdfFile(kVendor);
  EXPECT_EQ(m.ee_link(), "end_effector_link");  // the unique deepest leaf
  m.AddPlanarBase();
  EXPECT_TRUE(m.has_planar_base());
  ASSERT_EQ(m.num_joints(), 9);
  EXPECT_EQ(m.joint_names()[1], "base_y");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q[0] = 1.5;
  q[1] = -0.5;
  q[2] = M_PI / 2;
  const RobotModel arm = RobotModel::FromUrdfFile(kVendor);
  const Iso3 X_ref = Eigen::Translation3d(1.5, -0.5, 0) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()) *
                     EndEffectorPose(arm, Eigen::VectorXd::Zero(6));
  EXPECT_LT((EndEffectorPose(m, q).matrix() - X_ref.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(m.AddPlanarBase(), Error);
}

TEST(DefaultRobot, BodyDofsComposeAsTheContractSays) {
  // docs/formats.md#trajectory: body frame Trans(x, y, h + z) Rz(yaw) Ry(pitch) Rx(roll); at zero
  // body joints the kinematics are those of the planar model.
  const RobotModel planar = RobotModel::FromUrdfFile(kDefault);
  RobotModel m = planar;
  BodyDofConfig cfg;
  m.AddBodyDofs(cfg);
  ASSERT_EQ(m.num_joints(), 12);
  EXPECT_TRUE(m.has_body_dofs());
  EXPECT_EQ(m.base_joints(), 6);
  const std::vector<std::string> head = {"base_x", "base_y", "base_yaw", "base_z", "base_pitch", "base_roll"};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(m.joint_names()[static_cast<std::size_t>(i)], head[static_cast<std::size_t>(i)]);
  EXPECT_DOUBLE_EQ(m.joint(3).lower, cfg.z_min_m);
  EXPECT_DOUBLE_EQ(m.joint(4).upper, cfg.pitch_max_rad);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::VectorXd qp = RandomQ(planar, rng);
    Eigen::VectorXd q(12);
    const double z = 0.1 * u(rng), pitch = 0.3 * u(rng), roll = 0.2 * u(rng);
    q << qp.head<3>(), z, pitch, roll, qp.tail(6);
    // Independently: the planar model's tool pose in its base frame, re-based on the body.
    Eigen::VectorXd q0 = qp;
    q0.head<3>().setZero();
    const Iso3 X_BT = EndEffectorPose(planar, q0);  // in the footprint frame at the origin
    const double h = cfg.pivot_height_m;
    const Iso3 X_WBody = Eigen::Translation3d(qp[0], qp[1], h + z) * Eigen::AngleAxisd(qp[2], Vec3::UnitZ()) *
                         Eigen::AngleAxisd(pitch, Vec3::UnitY()) * Eigen::AngleAxisd(roll, Vec3::UnitX());
    const Iso3 X_ref = X_WBody * Eigen::Translation3d(0, 0, -h) * X_BT;
    ASSERT_LT((EndEffectorPose(m, q).matrix() - X_ref.matrix()).cwiseAbs().maxCoeff(), 1e-9) << trial;
    Eigen::VectorXd qz = q;
    qz.segment<3>(3).setZero();
    ASSERT_LT((EndEffectorPose(m, qz).matrix() - EndEffectorPose(planar, qp).matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
  EXPECT_TRUE(JacobianMatchesFd(m, Eigen::VectorXd::Constant(12, 0.1)));
  // The trunk rides on the body, the legs stay on the floor.
  for (const auto& s : m.collision_spheres()) {
    if (s.link == "body") {
      EXPECT_EQ(s.body, 5);
    }
    if (s.link == "leg_lf") {
      EXPECT_EQ(s.body, 2);
    }
  }
  EXPECT_THROW(m.AddBodyDofs(cfg), Error);
  BodyDofConfig bad;
  bad.z_min_m = 0.1;
  RobotModel again = planar;
  EXPECT_THROW(again.AddBodyDofs(bad), Error);
  REQUIRE_VENDOR();
  RobotModel arm = RobotModel::FromUrdfFile(kVendor);
  EXPECT_THROW(arm.AddBodyDofs(cfg), Error) << "no planar base";
}

TEST(RobotModel, LinksWithoutCollisionGeometryGetCapsulesAlongTheChain) {
  // Two revolute joints 0.4 m apart, no <collision> anywhere, and one mesh that is not there.
  const std::string xml = R"(<robot name="bare">
    <link name="base"/><link name="upper"><collision><geometry><mesh filename="package://nowhere/x.stl"/></geometry></collision></link>
    <link name="lower"/><link name="tip"/>
    <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="j2" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="t" type="fixed"><parent link="lower"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
  </robot>)";
  const RobotModel m = RobotModel::FromUrdfString(xml);
  EXPECT_EQ(m.skipped_collision_meshes(), 1);
  int on_j1 = 0, on_j2 = 0;
  for (const auto& s : m.collision_spheres()) {
    EXPECT_DOUBLE_EQ(s.radius, 0.05);
    if (s.body == 0) {
      ++on_j1;
      EXPECT_NEAR(s.center.head<2>().norm(), 0.0, 1e-12);  // along the segment j1 -> j2
      EXPECT_GE(s.center.z(), -1e-12);
      EXPECT_LE(s.center.z(), 0.4 + 1e-12);
    }
    if (s.body == 1) ++on_j2;
  }
  EXPECT_GE(on_j1, 8);  // 0.4 m at 0.05 m spacing
  EXPECT_GE(on_j2, 6);  // 0.3 m to the tip
  RobotModelConfig none;
  none.fallback_link_radius_m = 0;
  EXPECT_TRUE(RobotModel::FromUrdfString(xml, none).collision_spheres().empty());
}

TEST(RobotModel, CollisionMeshesAreCoveredBySpheres) {
  // A 0.2 x 0.1 x 0.3 m box mesh beside the URDF, referenced relatively and scaled by 2 in x.
  const auto dir = std::filesystem::temp_directory_path() / ("sweep_mesh_urdf_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  geometry::TriangleMesh box;
  for (int i = 0; i < 8; ++i) box.vertices.emplace_back(i & 1 ? 0.1 : 0.0, i & 2 ? 0.1 : 0.0, i & 4 ? 0.3 : 0.0);
  box.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
               {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  geometry::SaveMeshPly((dir / "box.ply").string(), box);
  std::ofstream((dir / "r.urdf")) << R"(<robot name="m"><link name="base"/>
    <link name="arm"><collision><geometry><mesh filename="box.ply" scale="2 1 1"/></geometry></collision></link>
    <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  const RobotModel m = RobotModel::FromUrdfFile((dir / "r.urdf").string());
  EXPECT_EQ(m.skipped_collision_meshes(), 0);
  ASSERT_FALSE(m.collision_spheres().empty());
  // Every point of the scaled box's surface lies inside a sphere.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 2000; ++i) {
    Vec3 p(0.2 * u(rng), 0.1 * u(rng), 0.3 * u(rng));
    p[i % 3] = (i / 3) % 2 ? (i % 3 == 0 ? 0.2 : i % 3 == 1 ? 0.1 : 0.3) : 0.0;  // onto a face
    bool inside = false;
    for (const auto& s : m.collision_spheres()) inside |= (s.center - p).norm() <= s.radius + 1e-12;
    ASSERT_TRUE(inside) << p.transpose();
  }
  std::filesystem::remove_all(dir);
}

TEST(RobotModel, BadInputErrorsNameTheProblem) {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { RobotModel::FromUrdfFile("/nonexistent.urdf"); }).find("/nonexistent.urdf"),
            std::string::npos);
  EXPECT_NE(message([] { RobotModel::FromUrdfString("hello", {}, "x.urdf"); }).find("not a URDF"),
            std::string::npos);
  EXPECT_NE(message([] { RobotModel::FromUrdfString("<robot name='a'><link name='l'/><bad", {}); })
                .find("not a valid URDF"),
            std::string::npos);
  EXPECT_NE(message([] { RobotModel::FromUrdfFile(kDefault, Cfg("", "nope")); }).find("'nope'"),
            std::string::npos);
  EXPECT_NE(message([] { RobotModel::FromUrdfFile(kDefault, Cfg("probe_tip", "body")); })
                .find("not below"),
            std::string::npos);
  const std::string floating =
      "<robot name='f'><link name='a'/><link name='b'/>"
      "<joint name='j' type='floating'><parent link='a'/><child link='b'/></joint></robot>";
  EXPECT_NE(message([&] { RobotModel::FromUrdfString(floating, Cfg("", "b")); }).find("unsupported"),
            std::string::npos);
  EXPECT_NE(message([] { RobotModelConfig c; c.default_velocity = -1; RobotModel::FromUrdfFile(kDefault, c); }).find("default_velocity"),
            std::string::npos);
}

TEST(RobotModel, UrdfShapeIsBoundedBeforeTheXmlParserSeesIt) {
  // 200,000 nested elements used to take seconds and then crash inside the XML parser; a chain
  // of 5,000 links is quadratic in urdfdom. Both are refused at once, naming the limit.
  auto refused = [](const std::string& xml, const std::string& needle) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      RobotModel::FromUrdfString(xml, {}, "deep.urdf");
    } catch (const Error& e) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return std::string(e.what()).find(needle) != std::string::npos && s < 5.0 * SWEEP_TIME_SCALE;
    }
    return false;
  };
  std::string deep = "<robot name='d'><link name='a'/>";
  for (int i = 0; i < 200000; ++i) deep += "<x>";
  EXPECT_TRUE(refused(deep, "nested more than 64 levels"));
  std::string chain = "<robot name='c'>";
  for (int i = 0; i < 5000; ++i) {
    chain += "<link name='l" + std::to_string(i) + "'/>";
    if (i) {
      chain += "<joint name='j" + std::to_string(i) + "' type='fixed'><parent link='l" + std::to_string(i - 1) +
               "'/><child link='l" + std::to_string(i) + "'/></joint>";
    }
  }
  chain += "</robot>";
  EXPECT_TRUE(refused(chain, "more than 2000 links"));
  // Comments, CDATA and quoted '>' do not count as nesting; a normal URDF passes.
  const std::string ok = "<?xml version='1.0'?><!-- <a><b><c> --><robot name='o'><link name='a'>"
                         "<visual><geometry><box size='1 1 1'/></geometry></visual></link></robot>";
  EXPECT_NO_THROW(RobotModel::FromUrdfString(ok, {}, "ok.urdf"));
}

TEST(RobotModel, CollisionSpheresAreBoundedBeforeTheyAreMade) {
  // A 9 m box (within the 10 m bound per primitive) on a link took 250,000 spheres and half a
  // second per load; a joint 20 km from its parent gave a fallback capsule of 260,000 spheres
  // (both found by fuzzing). The count is estimated first and refused with the link named.
  auto robot = [](const std::string& shape, const std::string& offset) {
    return "<robot name='r'><link name='base'/><link name='arm'>" + shape +
           "</link><link name='tip'/><joint name='j1' type='revolute'><parent link='base'/><child link='arm'/>"
           "<axis xyz='0 0 1'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
           "<joint name='j2' type='fixed'><parent link='arm'/><child link='tip'/><origin xyz='" + offset +
           "'/></joint></robot>";
  };
  const std::string box = "<collision><geometry><box size='9 9 9'/></geometry></collision>";
  try {
    RobotModel::FromUrdfString(robot(box, "0.3 0 0"), {}, "big.urdf");
    ADD_FAILURE() << "a 9 m box was covered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("link 'arm': its collision shape needs 185193 spheres"), std::string::npos)
        << e.what();
  }
  try {
    RobotModel::FromUrdfString(robot("", "20000 0 0"), {}, "far.urdf");
    ADD_FAILURE() << "a 20 km capsule was made";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the capsule along joint 'j1'"), std::string::npos) << e.what();
  }
  // A real part passes: a 0.3 m box and a 0.3 m link.
  const std::string small = "<collision><geometry><box size='0.3 0.1 0.1'/></geometry></collision>";
  const RobotModel ok = RobotModel::FromUrdfString(robot(small, "0.3 0 0"), {}, "ok.urdf");
  EXPECT_GT(ok.collision_spheres().size(), 0u);
  EXPECT_LT(ok.collision_spheres().size(), 20u);
}

TEST(LoadRobot, AddsThePlanarBaseMountAndBodyJointsAndRefusesWhatDoesNotFitNamingTheUrdf) {
  ASSERT_TRUE(std::filesystem::exists(kVendor)) << "test data missing: " << kVendor;
  RobotLoad how;
  how.ee = "end_effector_link";
  how.planar_base = true;
  how.mount_height_m = 0.25;
  const RobotModel mounted = LoadRobot(kVendor, how);
  ASSERT_EQ(mounted.num_joints(), 9);
  EXPECT_EQ(mounted.joint_names()[2], "base_yaw");
  EXPECT_EQ(mounted.ee_link(), "end_effector_link");
  // The mount raises the arm: the tool 0.25 m higher than on the floor, same joints.
  how.mount_height_m = 0;
  const RobotModel floor = LoadRobot(kVendor, how);
  KinematicsWorkspace a(mounted), b(floor);
  const Eigen::VectorXd q = floor.MidConfiguration();
  ForwardKinematics(mounted, q.data(), a);
  ForwardKinematics(floor, q.data(), b);
  EXPECT_NEAR(a.X_WE.translation().z() - b.X_WE.translation().z(), 0.25, 1e-12);
  how.body = BodyDofConfig{};
  EXPECT_EQ(LoadRobot(kVendor, how).num_joints(), 12) << "base_z, base_pitch, base_roll after the planar base";
  auto refusal = [](const std::string& urdf, const RobotLoad& h) {
    try {
      (void)LoadRobot(urdf, h);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  RobotLoad bad;
  bad.mount_height_m = 0.3;  // without a planar base added
  EXPECT_NE(refusal(kVendor, bad).find(kVendor + ": a mount height (0.3 m) needs a planar base added"),
            std::string::npos);
  bad = {};
  bad.body = BodyDofConfig{};
  EXPECT_NE(refusal(kVendor, bad).find("body degrees of freedom need a planar base"), std::string::npos);
  bad = {};
  bad.planar_base = true;
  bad.mount_height_m = 0.3;  // the default URDF names its own base joints
  EXPECT_NE(refusal(kDefault, bad).find("applies only to a planar base that sweep adds"), std::string::npos);
}

}  // namespace
}  // namespace sweep::robot
