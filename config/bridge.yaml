# sweep-bridge configuration.
robot: robot1               # the robot whose daemon feeds this bridge
domain: 0                   # DDS domain id; SWEEP_DOMAIN overrides, --domain wins
dds_config: ""              # Cyclone config URI or XML; "" = CYCLONEDDS_URI
backend: sim                # sim (kinematic simulator) | dds (JointCommand for a driver)
log_level: info
status_period_s: 1.0        # robot_status publication period
rate_hz: 500                # joint command rate
watchdog_periods: 3         # stale input stops the robot within this many periods
start_tolerance_rad: 0.05   # refuse a trajectory whose first point is farther from the state
time_scale: 1               # sim only: run K times faster than real time (tests, demos)
robot_urdf: ""              # "" = the default robot (config/robots/quadruped_gen3.urdf)
robot_ee: ""                # "" = the model's default end effector (probe_tip)
sim_time_constant_s: 0.02   # sim: per-joint first-order tracking lag
sim_position_noise: 0.0     # sim: Gaussian noise on measured positions (rad or m)
