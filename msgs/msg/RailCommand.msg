# Commanded carriage heights, one entry per cable, all arrays the same length.
std_msgs/Header header
string[] name    # cable names, as in the robot file
float64[] height # m, carriage height on its rail (world z)
