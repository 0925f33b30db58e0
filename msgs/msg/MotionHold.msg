# Asks the trajectory to pause (time-scale to a stop) while carriages move.
std_msgs/Header header
bool hold
string reason
