# The scripted operator of launch_scripts/human_circular.yaml (thesis chapter 5): standing 0.8 m from cable 8
# near its rail, the right arm reaching under the cable and back; id "1", as an Azure Kinect
# numbers its first body.
id: "1"
stand: [5.837, 0.093]
facing_deg: 42.1
right_arm:
  - {t: 9.0, elbow: [5.971, -0.055, 1.150], wrist: [6.008, -0.022, 0.900]}
  - {t: 11.0, elbow: [6.137, 0.094, 1.249], wrist: [6.342, 0.280, 1.000]}
  - {t: 12.5, elbow: [6.137, 0.094, 1.249], wrist: [6.342, 0.280, 1.000]}
  - {t: 14.0, elbow: [5.971, -0.055, 1.150], wrist: [6.008, -0.022, 0.900]}
