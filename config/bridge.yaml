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
