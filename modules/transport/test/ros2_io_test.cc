// The ros2 backend's wire side against raw Cyclone readers and writers of the ROS 2 types:
// joint names matched by name in any order, classic CDR (XCDR1) on every endpoint, the DDS
// names of ROS 2 (rt/<ns>/..., pkg::msg::dds_::Name_).
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <thread>

#include "ros2/ros2_interfaces.h"
#include "sweep/core/check.h"
#include "sweep/transport/participant.h"
#include "sweep/transport/ros2_io.h"

using namespace sweep::transport;

namespace {

dds_qos_t* Xcdr1Qos(bool reliable) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  dds_data_representation_id_t rep[1] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, rep);
  return q;
}

template <typename F>
bool Eventually(F f, double s = 5) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(int(s * 1000));
  while (std::chrono::steady_clock::now() < until) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

class Ros2Io : public ::testing::Test {
 protected:
  void SetUp() override {
    ParticipantOptions po;
    po.domain = 140 + static_cast<int>(::getpid() % 9);  // 140..148
    po.config = "file://" SWEEP_SOURCE_DIR "/config/cyclonedds-loopback.xml";
    p_ = std::make_unique<Participant>(po);
    robot_ = dds_create_participant(static_cast<dds_domainid_t>(po.domain), nullptr, nullptr);
    ASSERT_GT(robot_, 0);
  }
  void TearDown() override { dds_delete(robot_); }
  std::unique_ptr<Participant> p_;
  dds_entity_t robot_ = 0;
};

TEST_F(Ros2Io, JointStatesAreMatchedByNameAndCommandsArriveInArmOrder) {
  Ros2IoOptions o;
  o.ns = "r7";
  o.arm_joints = {"elbow", "shoulder"};
  Ros2RobotIo io(*p_, o);
  EXPECT_EQ(io.commands_topic(), "rt/r7/forward_position_controller/commands");
  EXPECT_EQ(io.joint_states_topic(), "rt/r7/joint_states");
  EXPECT_EQ(io.cmd_vel_topic(), "rt/r7/cmd_vel");

  // The robot: a JointState writer (ROS 2 default QoS, reliable) and a command reader.
  dds_qos_t* q = Xcdr1Qos(true);
  const dds_entity_t js_t = dds_create_topic(robot_, &sensor_msgs_msg_dds__JointState__desc, "rt/r7/joint_states", nullptr, nullptr);
  const dds_entity_t js_w = dds_create_writer(robot_, js_t, q, nullptr);
  const dds_entity_t c_t = dds_create_topic(robot_, &std_msgs_msg_dds__Float64MultiArray__desc,
                                            "rt/r7/forward_position_controller/commands", nullptr, nullptr);
  const dds_entity_t c_r = dds_create_reader(robot_, c_t, q, nullptr);
  const dds_entity_t v_t = dds_create_topic(robot_, &geometry_msgs_msg_dds__Twist__desc, "rt/r7/cmd_vel", nullptr, nullptr);
  const dds_entity_t v_r = dds_create_reader(robot_, v_t, q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(js_w, 0);
  ASSERT_GT(c_r, 0);

  Ros2ArmState arm;
  EXPECT_FALSE(io.LatestArm(arm));  // nothing yet
  auto send = [&](std::vector<const char*> names, std::vector<double> pos) {
    sensor_msgs_msg_dds__JointState_ m;
    std::memset(&m, 0, sizeof(m));
    m.header.frame_id = const_cast<char*>("");
    m.name._buffer = const_cast<char**>(names.data());
    m.name._length = m.name._maximum = static_cast<uint32_t>(names.size());
    m.position._buffer = pos.data();
    m.position._length = m.position._maximum = static_cast<uint32_t>(pos.size());
    dds_write(js_w, &m);
  };
  // Other order, an extra joint, no velocities: matched by name.
  ASSERT_TRUE(Eventually([&] {
    send({"wrist", "shoulder", "elbow"}, {9.0, 1.5, -0.25});
    return io.LatestArm(arm);
  }));
  ASSERT_EQ(arm.position.size(), 2u);
  EXPECT_EQ(arm.position[0], -0.25);  // elbow
  EXPECT_EQ(arm.position[1], 1.5);    // shoulder
  EXPECT_EQ(arm.velocity[0], 0.0);
  EXPECT_GT(arm.received_ns, 0);
  // A message lacking an arm joint is not taken; the missing joint is named.
  const auto before = arm.received_ns;
  send({"wrist", "shoulder"}, {1.0, 2.0});
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(io.LatestArm(arm));
  EXPECT_EQ(arm.received_ns, before);
  EXPECT_EQ(io.missing_joint(), "elbow");

  // Commands and twist arrive as sent, in the configured order.
  ASSERT_TRUE(Eventually([&] {
    dds_subscription_matched_status_t s;
    return dds_get_subscription_matched_status(c_r, &s) == 0 && s.current_count > 0;
  }));
  const double cmd[2] = {0.125, -2.5};
  std::vector<double> got;
  ASSERT_TRUE(Eventually([&] {
    io.PublishArmCommand(cmd, 2);
    void* b[1] = {nullptr};
    dds_sample_info_t info;
    const dds_return_t n = dds_take(c_r, b, &info, 1, 1);
    if (n > 0 && info.valid_data) {
      const auto& m = *static_cast<const std_msgs_msg_dds__Float64MultiArray_*>(b[0]);
      got.assign(m.data._buffer, m.data._buffer + m.data._length);
    }
    if (n > 0) dds_return_loan(c_r, b, n);
    return !got.empty();
  }));
  EXPECT_EQ(got, (std::vector<double>{0.125, -2.5}));
  double vx = 0, wz = 0;
  ASSERT_TRUE(Eventually([&] {
    io.PublishTwist(0.2, -0.1, 0.3);
    void* b[1] = {nullptr};
    dds_sample_info_t info;
    const dds_return_t n = dds_take(v_r, b, &info, 1, 1);
    if (n > 0 && info.valid_data) {
      vx = static_cast<const geometry_msgs_msg_dds__Twist_*>(b[0])->linear.x;
      wz = static_cast<const geometry_msgs_msg_dds__Twist_*>(b[0])->angular.z;
    }
    if (n > 0) dds_return_loan(v_r, b, n);
    return vx != 0;
  }));
  EXPECT_EQ(vx, 0.2);
  EXPECT_EQ(wz, 0.3);
}

TEST_F(Ros2Io, RefusesNamesThatAreNotRosNames) {
  Ros2IoOptions o;
  o.arm_joints = {"a"};
  o.ns = "/bad/";
  EXPECT_THROW(Ros2RobotIo(*p_, o), sweep::Error);
  o.ns = "";
  o.controller = "has space";
  EXPECT_THROW(Ros2RobotIo(*p_, o), sweep::Error);
  o.controller = "forward_position_controller";
  o.arm_joints.clear();
  EXPECT_THROW(Ros2RobotIo(*p_, o), sweep::Error);
}

}  // namespace
