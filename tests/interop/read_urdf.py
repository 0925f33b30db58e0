#!/usr/bin/env python3
"""What an independent URDF reader (yourdfpy) finds in a URDF file, as JSON on stdout.

Usage: read_urdf.py FILE [JOINT=VALUE ...]

Prints the root link, every link, every joint (type, parent, child, origin translation, axis,
limits) and, with the joints set to the values given, the pose of every link in the root frame
(translation only), as yourdfpy's own forward kinematics computes it.
"""
import json
import sys

import yourdfpy

urdf = yourdfpy.URDF.load(sys.argv[1], build_scene_graph=True, load_meshes=False)
values = {name: float(value) for name, value in (a.split("=", 1) for a in sys.argv[2:])}
if values:
    urdf.update_cfg(values)
root = urdf.base_link
joints = []
for joint in urdf.robot.joints:
    limit = joint.limit
    joints.append({
        "name": joint.name,
        "type": joint.type,
        "parent": joint.parent,
        "child": joint.child,
        "origin": [float(x) for x in joint.origin[:3, 3]] if joint.origin is not None else [0, 0, 0],
        "axis": [float(x) for x in joint.axis] if joint.axis is not None else None,
        "limit": None if limit is None else {
            "lower": limit.lower, "upper": limit.upper, "velocity": limit.velocity,
            "effort": limit.effort},
    })
links = [link.name for link in urdf.robot.links]
placed = {name: [float(x) for x in urdf.get_transform(name, root)[:3, 3]] for name in links}
print(json.dumps({"name": urdf.robot.name, "root": root, "links": links, "joints": joints,
                  "placed": placed}))
