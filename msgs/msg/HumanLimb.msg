# A limb: a capsule between two joints of the same person.
string name                    # torso, head, right_forearm, …
string joint_a                 # one end, a joint name of the person
string joint_b                 # the other end (the same joint for a sphere, such as a hand)
float64 radius                 # m, the limb's own radius, before the tracker's uncertainty
