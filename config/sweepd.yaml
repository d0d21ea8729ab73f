# sweepd configuration. Load order: these defaults' file, then conf.d/*.yaml beside it,
# then command-line flags. Every problem is reported at once at start-up
# (`sweepd --config sweepd.yaml --check-config` validates and prints the effective config).
robot: robot1               # this daemon's robot id: topics rq/robot1/<Service>Request, ...
domain: 0                   # DDS domain id; SWEEP_DOMAIN overrides, --domain wins
dds_config: ""              # Cyclone config URI or XML; "" = the CYCLONEDDS_URI environment
store_dir: /var/lib/sweep   # SQLite store (WAL) and blobs; systemd's StateDirectory
workers: 4                  # request handler threads
log_level: info             # trace|debug|info|warn|error|off
status_period_s: 1.0        # robot_status publication period (also on every change)
liveliness_lease_s: 3.0     # a monitor marks the robot lost after this long without a sign
upload_idle_timeout_s: 60   # an upload with no chunk for this long is discarded
max_upload_mb: 4096         # largest scan bundle accepted
max_upload_file_mb: 64      # largest file inside a bundle (a frame, a cloud file)
max_uploads_per_client: 4   # uploads one client may have in progress at once
# Retention (sweepctl store): when a bound is exceeded the oldest items that nothing keeps are
# removed (never a pinned item, one referred to by a stored plan, trajectory or execution, or
# one younger than retention_min_age_s). 0 = no bound.
retention_max_mb: 20480
retention_max_scans: 0
retention_max_scenes: 0
retention_max_surfaces: 0
retention_max_plans: 0
retention_max_trajectories: 0
retention_max_executions: 0
retention_min_age_s: 600
retention_period_s: 300     # automatic collection every 5 minutes (0: only sweepctl store --gc)
reply_cache: 512            # answered requests kept per service for idempotent retries
mission_time_limit_s: 10    # default time limit of mission requests that give none
robot_urdf: ""              # whole-body robot model; "" = config/robots default
robot_ee: ""                # its end-effector link; "" = the model default (probe_tip)
robot_body_dofs: false      # a legged base that also moves its body: base_z, base_pitch, base_roll
                            # (docs/formats.md#trajectory); sweep-bridge must be configured the same
robot_body_pivot_height: 0.5  # the body's pivot (trunk centre) above the floor, m
coverage_floor_clearance_m: 0  # the floor is z = 0: coverage paths on steep surfaces keep this
                            # high above it (the tool's radius), m; 0: off (scans in a camera frame)
robot_planar_base: false    # add base_x, base_y, base_yaw to a fixed-base arm URDF (sweep-bridge the same)
robot_mount_height_m: 0     # with robot_planar_base: the arm's base this high above the floor, m
trajectory_base_planner: true  # base moves planned in SE(2) on the floor with the arm carried, the
                            # legs kept off low obstacles; false: in the whole joint space
