# Every monitored pair at one instant.
std_msgs/Header header
ClearancePair[] pairs
# Why the people beside the robot are not known at this instant (no fresh skeleton, a person
# whose tracking is lost, a frame with no transform); empty: they are, or no tracker is read.
# While it is not empty the platform holds.
string people_unknown
