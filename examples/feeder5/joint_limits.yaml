# MoveIt-style joint limits of the feeder5 example (assumed: drive limits of a fast press-line
# feeder). The task channels x, z, pitch have none here: kinetime limits them to 1.25 x the
# original cycle's own peaks.
joint_limits:
  D1:
    has_velocity_limits: true
    max_velocity: 4.0
    has_acceleration_limits: true
    max_acceleration: 12.0
    has_jerk_limits: true
    max_jerk: 400.0
  R2:
    has_velocity_limits: true
    max_velocity: 5.5
    has_acceleration_limits: true
    max_acceleration: 35.0
    has_jerk_limits: true
    max_jerk: 600.0
  D4:
    has_velocity_limits: true
    max_velocity: 3.0
    has_acceleration_limits: true
    max_acceleration: 20.0
    has_jerk_limits: true
    max_jerk: 400.0
  R5:
    has_velocity_limits: true
    max_velocity: 6.0
    has_acceleration_limits: true
    max_acceleration: 60.0
    has_jerk_limits: true
    max_jerk: 1000.0
  R6:
    has_velocity_limits: true
    max_velocity: 6.0
    has_acceleration_limits: true
    max_acceleration: 25.0
    has_jerk_limits: true
    max_jerk: 400.0
