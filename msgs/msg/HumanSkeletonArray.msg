# Every person a tracker saw at one instant (stamp: when the tracker saw them).
std_msgs/Header header
HumanSkeleton[] people
