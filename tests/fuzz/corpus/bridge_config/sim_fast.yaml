heartbeat_timeout_s: 0.5
sim_position_noise: 0.001
time_scale: 20
