#include "sweep/transport/ros2_io.h"

#include <cmath>
#include <cstring>
#include <mutex>

#include "dds_util.h"
#include "ros2/ros2_interfaces.h"
#include "rpc.h"
#include "sweep/core/cancel.h"

namespace sweep::transport {

namespace detail {
SWEEP_DDS_TYPE(std_msgs_msg_dds__Float64MultiArray_);
SWEEP_DDS_TYPE(geometry_msgs_msg_dds__Twist_);
SWEEP_DDS_TYPE(geometry_msgs_msg_dds__Pose_);
SWEEP_DDS_TYPE(sensor_msgs_msg_dds__JointState_);
SWEEP_DDS_TYPE(nav_msgs_msg_dds__Odometry_);
}  // namespace detail

using namespace detail;

namespace {

/// rmw_cyclonedds speaks classic CDR: XCDR1 only, on both sides.
void Xcdr1(dds_qos_t* q) {
  dds_data_representation_id_t rep[1] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, rep);
}
void CommandQos(dds_qos_t* q) {
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  Xcdr1(q);
}
void StateQos(dds_qos_t* q) {
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  Xcdr1(q);
}
bool ValidRosName(const std::string& s, bool allow_empty) {
  if (s.empty()) return allow_empty;
  if (s.front() == '/' || s.back() == '/') return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/')) return false;
  return s.find("//") == std::string::npos;
}
}  // namespace

struct Ros2RobotIo::Impl {
  Ros2IoOptions o;
  std::string prefix;  // "rt/" or "rt/<ns>/"
  Entity cmd_topic, twist_topic, pose_topic, js_topic, odom_topic;
  Entity cmd_writer, twist_writer, pose_writer, js_reader, odom_reader;
  std::mutex mu;
  std::vector<double> cmd_buf;
  // Cached name match: index in the message of each arm joint (-1 unknown).
  std::vector<std::string> cached_names;
  std::vector<int> index;
  Ros2ArmState arm;
  bool have_arm = false;
  Ros2Odometry odom;
  bool have_odom = false;
  std::string missing;
};

Ros2RobotIo::Ros2RobotIo(Participant& p, const Ros2IoOptions& o) : impl_(std::make_unique<Impl>()) {
  SWEEP_THROW_UNLESS(!o.arm_joints.empty(), "ros2 backend: no arm joints to command");
  SWEEP_THROW_UNLESS(ValidRosName(o.ns, true), "ros2.namespace '{}' is not a ROS name (letters, digits, _ and inner /)",
                     o.ns);
  SWEEP_THROW_UNLESS(ValidRosName(o.controller, false), "ros2.controller '{}' is not a ROS name", o.controller);
  auto& m = *impl_;
  m.o = o;
  m.prefix = o.ns.empty() ? "rt/" : "rt/" + o.ns + "/";
  const auto h = p.handle();
  m.cmd_topic = Entity(CreateTopic<std_msgs_msg_dds__Float64MultiArray_>(h, commands_topic()));
  m.js_topic = Entity(CreateTopic<sensor_msgs_msg_dds__JointState_>(h, joint_states_topic()));
  Qos cq, sq;
  CommandQos(cq.get());
  StateQos(sq.get());
  m.cmd_writer = Entity(Check(dds_create_writer(h, m.cmd_topic.get(), cq.get(), nullptr), "dds_create_writer(commands)"));
  m.js_reader = Entity(Check(dds_create_reader(h, m.js_topic.get(), sq.get(), nullptr), "dds_create_reader(joint_states)"));
  if (o.odometry) {
    m.twist_topic = Entity(CreateTopic<geometry_msgs_msg_dds__Twist_>(h, cmd_vel_topic()));
    m.odom_topic = Entity(CreateTopic<nav_msgs_msg_dds__Odometry_>(h, odom_topic()));
    m.twist_writer = Entity(Check(dds_create_writer(h, m.twist_topic.get(), cq.get(), nullptr), "dds_create_writer(cmd_vel)"));
    m.odom_reader = Entity(Check(dds_create_reader(h, m.odom_topic.get(), sq.get(), nullptr), "dds_create_reader(odom)"));
  }
  if (o.body_pose) {
    m.pose_topic = Entity(CreateTopic<geometry_msgs_msg_dds__Pose_>(h, body_pose_topic()));
    m.pose_writer = Entity(Check(dds_create_writer(h, m.pose_topic.get(), cq.get(), nullptr), "dds_create_writer(body_pose)"));
  }
  const std::size_t n = o.arm_joints.size();
  m.cmd_buf.assign(n, 0.0);
  m.index.assign(n, -1);
  m.arm.position.assign(n, 0.0);
  m.arm.velocity.assign(n, 0.0);
  m.cached_names.reserve(64);
}

Ros2RobotIo::~Ros2RobotIo() = default;

std::string Ros2RobotIo::commands_topic() const { return impl_->prefix + impl_->o.controller + "/commands"; }
std::string Ros2RobotIo::cmd_vel_topic() const { return impl_->prefix + "cmd_vel"; }
std::string Ros2RobotIo::body_pose_topic() const { return impl_->prefix + "body_pose"; }
std::string Ros2RobotIo::joint_states_topic() const { return impl_->prefix + "joint_states"; }
std::string Ros2RobotIo::odom_topic() const { return impl_->prefix + "odom"; }

void Ros2RobotIo::PublishArmCommand(const double* q, int n) {
  auto& m = *impl_;
  SWEEP_CHECK(n == static_cast<int>(m.cmd_buf.size()));
  std_msgs_msg_dds__Float64MultiArray_ msg;
  std::memset(&msg, 0, sizeof(msg));
  std::lock_guard<std::mutex> lk(m.mu);
  std::copy(q, q + n, m.cmd_buf.begin());
  msg.data._buffer = m.cmd_buf.data();
  msg.data._length = msg.data._maximum = static_cast<std::uint32_t>(n);
  msg.data._release = false;
  const dds_return_t rc = dds_write(m.cmd_writer.get(), &msg);
  if (rc < 0) log::Warn("ros2: dds_write({}) failed: {}", commands_topic(), dds_strretcode(rc));
}

void Ros2RobotIo::PublishTwist(double vx, double vy, double wz) {
  if (!impl_->twist_writer) return;
  geometry_msgs_msg_dds__Twist_ t;
  std::memset(&t, 0, sizeof(t));
  t.linear.x = vx;
  t.linear.y = vy;
  t.angular.z = wz;
  const dds_return_t rc = dds_write(impl_->twist_writer.get(), &t);
  if (rc < 0) log::Warn("ros2: dds_write({}) failed: {}", cmd_vel_topic(), dds_strretcode(rc));
}

void Ros2RobotIo::PublishBodyPose(double z, double pitch, double roll) {
  if (!impl_->pose_writer) return;
  // R = Ry(pitch) Rx(roll) as a quaternion (yaw 0: the base's yaw is the planar joint's).
  const double cp = std::cos(pitch / 2), sp = std::sin(pitch / 2), cr = std::cos(roll / 2), sr = std::sin(roll / 2);
  geometry_msgs_msg_dds__Pose_ ps;
  std::memset(&ps, 0, sizeof(ps));
  ps.position.z = z;
  ps.orientation.w = cp * cr;
  ps.orientation.x = cp * sr;
  ps.orientation.y = sp * cr;
  ps.orientation.z = -sp * sr;
  const dds_return_t rc = dds_write(impl_->pose_writer.get(), &ps);
  if (rc < 0) log::Warn("ros2: dds_write({}) failed: {}", body_pose_topic(), dds_strretcode(rc));
}

bool Ros2RobotIo::LatestArm(Ros2ArmState& out) {
  auto& m = *impl_;
  std::lock_guard<std::mutex> lk(m.mu);
  void* bufs[1] = {nullptr};
  dds_sample_info_t info;
  for (;;) {
    const dds_return_t got = dds_take(m.js_reader.get(), bufs, &info, 1, 1);
    if (got <= 0) break;
    if (info.valid_data) {
      const auto& js = *static_cast<const sensor_msgs_msg_dds__JointState_*>(bufs[0]);
      // Re-match names only when the robot's name list changed.
      bool same = js.name._length == m.cached_names.size();
      for (std::uint32_t i = 0; same && i < js.name._length; ++i)
        same = js.name._buffer[i] && m.cached_names[i] == js.name._buffer[i];
      if (!same) {
        m.cached_names.clear();
        for (std::uint32_t i = 0; i < js.name._length; ++i) m.cached_names.emplace_back(js.name._buffer[i] ? js.name._buffer[i] : "");
        m.missing.clear();
        for (std::size_t a = 0; a < m.o.arm_joints.size(); ++a) {
          m.index[a] = -1;
          for (std::size_t i = 0; i < m.cached_names.size(); ++i)
            if (m.cached_names[i] == m.o.arm_joints[a]) m.index[a] = static_cast<int>(i);
          if (m.index[a] < 0 && m.missing.empty()) m.missing = m.o.arm_joints[a];
        }
      }
      bool complete = true;
      for (std::size_t a = 0; a < m.index.size(); ++a) {
        const int i = m.index[a];
        if (i < 0 || static_cast<std::uint32_t>(i) >= js.position._length) {
          complete = false;
          break;
        }
      }
      if (complete) {
        for (std::size_t a = 0; a < m.index.size(); ++a) {
          const auto i = static_cast<std::uint32_t>(m.index[a]);
          m.arm.position[a] = js.position._buffer[i];
          m.arm.velocity[a] = i < js.velocity._length ? js.velocity._buffer[i] : 0.0;
        }
        m.arm.received_ns = SteadyNowNs();
        m.arm.stamp_ns = static_cast<std::int64_t>(js.header.stamp.sec) * 1000000000 + js.header.stamp.nanosec;
        m.have_arm = true;
      }
    }
    dds_return_loan(m.js_reader.get(), bufs, got);
  }
  if (!m.have_arm) return false;
  out.received_ns = m.arm.received_ns;
  out.stamp_ns = m.arm.stamp_ns;
  out.position.assign(m.arm.position.begin(), m.arm.position.end());
  out.velocity.assign(m.arm.velocity.begin(), m.arm.velocity.end());
  return true;
}

bool Ros2RobotIo::LatestOdometry(Ros2Odometry& out) {
  auto& m = *impl_;
  if (!m.odom_reader) return false;
  std::lock_guard<std::mutex> lk(m.mu);
  void* bufs[1] = {nullptr};
  dds_sample_info_t info;
  for (;;) {
    const dds_return_t got = dds_take(m.odom_reader.get(), bufs, &info, 1, 1);
    if (got <= 0) break;
    if (info.valid_data) {
      const auto& o = *static_cast<const nav_msgs_msg_dds__Odometry_*>(bufs[0]);
      m.odom.received_ns = SteadyNowNs();
      m.odom.x = o.pose.pose.position.x;
      m.odom.y = o.pose.pose.position.y;
      m.odom.z = o.pose.pose.position.z;
      m.odom.qx = o.pose.pose.orientation.x;
      m.odom.qy = o.pose.pose.orientation.y;
      m.odom.qz = o.pose.pose.orientation.z;
      m.odom.qw = o.pose.pose.orientation.w;
      m.odom.vx = o.twist.twist.linear.x;
      m.odom.vy = o.twist.twist.linear.y;
      m.odom.wz = o.twist.twist.angular.z;
      m.have_odom = true;
    }
    dds_return_loan(m.odom_reader.get(), bufs, got);
  }
  if (!m.have_odom) return false;
  out = m.odom;
  return true;
}

std::string Ros2RobotIo::missing_joint() const {
  std::lock_guard<std::mutex> lk(impl_->mu);
  return impl_->missing;
}

}  // namespace sweep::transport
