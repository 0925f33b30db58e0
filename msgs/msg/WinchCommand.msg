# Commanded cable lengths, one entry per cable, all arrays the same length.
std_msgs/Header header
string[] name      # cable names, as in the robot file
float64[] length   # m, from the rail carriage's exit point to the platform anchor
float64[] velocity # m/s, rate of change of length (positive pays cable out)
