# Clearance between two cables, or between a cable and an operator's limb.
uint8 CABLE_CABLE=0
uint8 CABLE_HUMAN=1

uint8 kind
string cable_a                 # first cable name
string cable_b                 # second cable name (empty for CABLE_HUMAN)
string person                  # tracked person id (empty for CABLE_CABLE)
string limb                    # limb name (empty for CABLE_CABLE)
float64 distance               # m, shortest distance between the two
float64 threshold              # m, below this the pair counts as too close
geometry_msgs/Point point_a    # closest point on cable_a, world frame
geometry_msgs/Point point_b    # closest point on cable_b or the limb, world frame
