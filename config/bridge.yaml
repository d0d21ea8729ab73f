# sweep-bridge configuration (every key optional; the values below are the defaults).
robot: robot1               # the robot whose daemon feeds this bridge
domain: 0                   # DDS domain id; SWEEP_DOMAIN overrides, --domain wins
dds_config: ""              # Cyclone config URI or XML; "" = CYCLONEDDS_URI
backend: sim                # sim (kinematic simulator) | ros2 (a ROS 2 robot over DDS, see ros2 below)
log_level: info
state_dir: ""               # the latched e-stop lives here; "" = $STATE_DIRECTORY (systemd), else
                            # ~/.local/state/sweep/bridge-<robot>
status_period_s: 1.0        # robot_status publication period
joint_state_rate_hz: 100    # rt/<robot>/joint_states rate
rate_hz: 500                # joint command rate
heartbeat_timeout_s: 0.25   # sweepd's heartbeat absent this long -> controlled stop
watchdog_periods: 3         # ... confirmed on this many consecutive ticks
start_tolerance_rad: 0.05   # refuse a trajectory whose first point is farther from the state
goal_tolerance: 0.002       # settled: every joint this close to the last point (rad or m) ...
settle_s: 1.0               # ... within this long after it, else the execution ends with exit 3
time_scale: 1               # sim only: run K times faster than real time (tests, demos)
robot_urdf: ""              # "" = the default robot (config/robots/quadruped_gen3.urdf)
robot_ee: ""                # "" = the model's default end effector (probe_tip)
robot_body_dofs: false      # the robot moves its body (base_z, base_pitch, base_roll): as in sweepd.yaml
robot_body_pivot_height: 0.5
robot_planar_base: false    # as sweepd: add base_x, base_y, base_yaw to a fixed-base arm URDF
robot_mount_height_m: 0     # as sweepd: the arm's base this high above the floor, m
sim_time_constant_s: 0.02   # sim: per-joint first-order tracking lag
sim_position_noise: 0.0     # sim: Gaussian noise on measured positions (rad or m)
# Limits: position and velocity come from the URDF (velocity_limits may only lower them);
# the URDF has no acceleration limits, so they are set here (rad/s^2 or m/s^2).
default_acceleration: 5.0
acceleration_limits: {}     # e.g. {joint_1: 3.0, joint_2: 3.0}
velocity_limits: {}         # e.g. {joint_6: 1.0}
base_limits:                # a planar base (base_x, base_y, base_yaw), also for cmd_vel
  linear_velocity: 0.5      # m/s (each of x and y; |v| of cmd_vel)
  linear_acceleration: 1.0  # m/s^2
  angular_velocity: 1.0     # rad/s
  angular_acceleration: 2.0 # rad/s^2
ros2:                       # backend ros2 (docs/interfaces.md#ros2)
  namespace: ""             # topics rt/<namespace>/...; "" = rt/cmd_vel, rt/joint_states, ...
  controller: forward_position_controller   # rt/<ns>/<controller>/commands
  arm_joints: []            # command order; [] = the URDF's arm joints in URDF order
  state_timeout_s: 0.1      # no joint_states or odom this long -> stop, exit 4
  base_gains:               # cmd_vel = planned velocity + k * (planned pose - odom), base frame
    k_xy: 2.0               # 1/s
    k_yaw: 2.0              # 1/s
