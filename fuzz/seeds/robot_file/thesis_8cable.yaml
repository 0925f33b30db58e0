# The 6-DOF, 8-cable crossed CDPM of Youssef (UQAC 2020), thesis Tables 2 and 4.
# Carriages of odd cables start high (7.5 m) and hold the platform's lower anchors;
# even cables start low (0.5 m) and hold the upper anchors (crossed configuration).
name: thesis_8cable
frame_id: world
weight_n: 25.0
external_wrench: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
workspace_box: {min: [0.0, 0.0, 0.0], max: [7.0, 7.0, 7.5]}
actuators:
  winch_max_speed: 5.0
  carriage_max_speed: 1.0
  carriage_max_accel: 10.0
  carriage_min_gap: 0.1
  # The carriage drives as second-order systems (the plant's `rail_model: second_order`, and the
  # controllers' prediction of where the carriages will be): assumed values, the thesis gives none.
  carriage_damping: 0.7
  carriage_natural_frequency_hz: 2.0
cables:
  - name: cable_1
    rail_xy: [0.0, 0.0]
    attachment_z: 7.5
    z_limits: [0.0, 10.0]
    anchor: [-0.15, -0.25, -0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_2
    rail_xy: [0.0, 0.0]
    attachment_z: 0.5
    z_limits: [0.0, 10.0]
    anchor: [-0.25, -0.15, 0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_3
    rail_xy: [0.0, 7.0]
    attachment_z: 7.5
    z_limits: [0.0, 10.0]
    anchor: [-0.15, 0.25, -0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_4
    rail_xy: [0.0, 7.0]
    attachment_z: 0.5
    z_limits: [0.0, 10.0]
    anchor: [-0.25, 0.15, 0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_5
    rail_xy: [7.0, 7.0]
    attachment_z: 7.5
    z_limits: [0.0, 10.0]
    anchor: [0.15, 0.25, -0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_6
    rail_xy: [7.0, 7.0]
    attachment_z: 0.5
    z_limits: [0.0, 10.0]
    anchor: [0.25, 0.15, 0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_7
    rail_xy: [7.0, 0.0]
    attachment_z: 7.5
    z_limits: [0.0, 10.0]
    anchor: [0.15, -0.25, -0.25]
    tension_limits: [20.0, 120.0]
  - name: cable_8
    rail_xy: [7.0, 0.0]
    attachment_z: 0.5
    z_limits: [0.0, 10.0]
    anchor: [0.25, -0.15, 0.25]
    tension_limits: [20.0, 120.0]
