# Every monitored pair at one instant.
std_msgs/Header header
ClearancePair[] pairs
