"""The thesis robot (Tables 2 and 4) and its inverse kinematics, written independently of the
Rust code for the fixture generators beside this file."""
import numpy as np
from scipy.spatial.transform import Rotation

# Table 4: rail x, y of carriages A_1..A_8 (home heights 7.5 / 0.5 m alternate).
RAILS = np.array([[0, 0], [0, 0], [0, 7], [0, 7], [7, 7], [7, 7], [7, 0], [7, 0]], float)
# Table 2: platform anchors B_1..B_8 in the platform frame (m).
ANCHORS = np.array([
    [-0.15, -0.25, -0.25], [-0.25, -0.15, 0.25], [-0.15, 0.25, -0.25], [-0.25, 0.15, 0.25],
    [0.15, 0.25, -0.25], [0.25, 0.15, 0.25], [0.15, -0.25, -0.25], [0.25, -0.15, 0.25],
])


def rotation_matrix(rpy):
    """REP-103 fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll) = extrinsic "xyz"."""
    return Rotation.from_euler("xyz", rpy).as_matrix()


def cable_spans(position, rpy, heights):
    """Per cable: the vector from platform anchor to carriage, and the anchor offset R b_i."""
    offsets = ANCHORS @ rotation_matrix(rpy).T
    carriages = np.column_stack([RAILS, heights])
    return carriages - (np.asarray(position) + offsets), offsets
