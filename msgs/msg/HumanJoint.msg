# One tracked joint of a person.
string name                    # canonical joint name: pelvis, neck, head, left_shoulder, …
geometry_msgs/Point position   # m, in the header's frame of the HumanSkeletonArray
float64 confidence             # 0 … 1 as the tracker gives it (1 when it gives none)
