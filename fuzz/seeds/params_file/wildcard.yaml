/**:
  ros__parameters:
    rate_hz: 10.0
    mode: lockstep
    initial_pose: [3.0, 3.5, 4.0, 0.0, 0.0, 0.0]
