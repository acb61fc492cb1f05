# examples/press7's joint limits, and J1's drive rating (ros2_control's max_effort [N m]): the
# URDF's effort = 20000 on every joint is a placeholder; this wins over it.
joint_limits:
  J1:
    has_effort_limits: true
    max_effort: 25000
    has_velocity_limits: true
    max_velocity: 2.5
    has_acceleration_limits: true
    max_acceleration: 12
    has_jerk_limits: true
    max_jerk: 300
  J2:
    has_velocity_limits: true
    max_velocity: 1.6
    has_acceleration_limits: true
    max_acceleration: 10
    has_jerk_limits: true
    max_jerk: 300
  J3:
    has_velocity_limits: true
    max_velocity: 1.7
    has_acceleration_limits: true
    max_acceleration: 12
    has_jerk_limits: true
    max_jerk: 300
  J4:
    has_velocity_limits: true
    max_velocity: 2.5
    has_acceleration_limits: true
    max_acceleration: 15
    has_jerk_limits: true
    max_jerk: 400
  J5:
    has_velocity_limits: true
    max_velocity: 2.5
    has_acceleration_limits: true
    max_acceleration: 15
    has_jerk_limits: true
    max_jerk: 400
  J6:
    has_velocity_limits: true
    max_velocity: 3.5
    has_acceleration_limits: true
    max_acceleration: 20
    has_jerk_limits: true
    max_jerk: 500
  J7:
    has_velocity_limits: true
    max_velocity: 3.0
    has_acceleration_limits: true
    max_acceleration: 20
    has_jerk_limits: true
    max_jerk: 500
