# An operator standing 0.8 m beside cable 8 where it passes at head height (about a third of
# the way from its carriage to the platform), reaching up under it: the forearm comes within
# 0.25 m of the cable (the hand within 0.2 m) were its carriage to stay at 0.35 m, where the
# predictive rule has it then on the circular trajectory. Used by launch_scripts/operator_kinect.yaml's
# test, which publishes it as an Azure Kinect would (tests/interop/cyclone_kinect.py), and by
# `cdpm simulate --human`. Times are seconds from the run's start.
id: "1"
stand: [5.554, 0.324]
facing_deg: 45.0
right_arm:
  - {t: 9.0, elbow: [5.710, 0.169, 1.150], wrist: [5.745, 0.204, 0.900]}
  - {t: 11.0, elbow: [5.873, 0.501, 1.110], wrist: [6.049, 0.819, 1.070]}
  - {t: 13.0, elbow: [5.873, 0.501, 1.110], wrist: [6.049, 0.819, 1.070]}
  - {t: 14.5, elbow: [5.710, 0.169, 1.150], wrist: [5.745, 0.204, 0.900]}
