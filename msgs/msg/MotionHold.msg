# Asks the trajectory to pause (time-scale to a stop): on motion_hold while carriages move, and
# on plant_hold while the plant holds (there the stamp is the tick whose command the platform
# stands at).
std_msgs/Header header
bool hold
string reason
