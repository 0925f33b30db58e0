# One decision of the reconfiguration rule.
uint8 MOVED=0     # a carriage moved to open the clearance
uint8 AT_LIMIT=1  # the carriage that should move is at its limit (held)

std_msgs/Header header
uint8 kind
string cable_a    # the pair that came too close, or the cable that came too close to a limb
string cable_b    # (empty for a limb)
string person     # the person whose limb it was (empty for two cables)
string limb       # that limb (empty for two cables)
float64 distance  # m, their distance when the rule fired
string moved      # the cable whose carriage moved (or would have moved)
float64 height    # m, that carriage's new (or held) height
