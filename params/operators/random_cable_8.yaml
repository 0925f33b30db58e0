# The scripted operator of launch_scripts/human_random.yaml (thesis chapter 5): standing 0.8 m from cable 8
# near its rail, the right arm reaching under the cable and back; id "1", as an Azure Kinect
# numbers its first body.
id: "1"
stand: [5.575, 0.500]
facing_deg: 38.7
right_arm:
  - {t: 0.3, elbow: [5.700, 0.344, 1.150], wrist: [5.739, 0.375, 0.900]}
  - {t: 1.4, elbow: [5.874, 0.483, 1.249], wrist: [6.090, 0.657, 1.000]}
  - {t: 3.0, elbow: [5.874, 0.483, 1.249], wrist: [6.090, 0.657, 1.000]}
  - {t: 4.5, elbow: [5.700, 0.344, 1.150], wrist: [5.739, 0.375, 0.900]}
