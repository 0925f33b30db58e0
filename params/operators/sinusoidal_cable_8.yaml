# The scripted operator of launch_scripts/human_sinusoidal.yaml (thesis chapter 5): standing 0.8 m from cable 8
# near its rail, the right arm reaching under the cable and back; id "1", as an Azure Kinect
# numbers its first body.
id: "1"
stand: [5.755, 0.190]
facing_deg: 41.9
right_arm:
  - {t: 8.5, elbow: [5.889, 0.041, 1.150], wrist: [5.926, 0.075, 0.900]}
  - {t: 10.0, elbow: [6.055, 0.190, 1.249], wrist: [6.261, 0.375, 1.000]}
  - {t: 13.5, elbow: [6.055, 0.190, 1.249], wrist: [6.261, 0.375, 1.000]}
  - {t: 15.0, elbow: [5.889, 0.041, 1.150], wrist: [5.926, 0.075, 0.900]}
