# Tension allocation for the commanded pose and carriage heights.
std_msgs/Header header
string[] name      # cable names, as in the robot file
float64[] tension  # N, one per cable
bool feasible      # every tension within its limits while balancing the wrench
float64 margin     # N, smallest distance of a tension to its nearest limit (negative: infeasible; -inf: no solution at all)
string method      # "fast", "qp" or "lp"
