backend: ros2
rate_hz: 250
acceleration_limits: {joint_1: 3.0, joint_2: 3.0}
velocity_limits: {joint_6: 1.0}
base_limits: {linear_velocity: 0.3, angular_velocity: 0.5}
ros2:
  namespace: spot
  arm_joints: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
  state_timeout_s: 0.2
  base_gains: {k_xy: 1.5, k_yaw: 1.0}
