robot: r1
store_dir: /tmp/x
robot_body_dofs: true
