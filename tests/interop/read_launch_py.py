#!/usr/bin/env python3
"""What a ROS 2 Python launch file names, without ROS 2: `launch` and `launch_ros` are replaced
by stand-ins that record what the file builds, its `generate_launch_description()` is called,
and the result is printed as JSON: every Node (package, executable, namespace, parameters, with
launch configurations as {"configuration": name} and their declared defaults), and every
process-exit handler (whose process, and whether it shuts the launch down).

  python3 tests/interop/read_launch_py.py launch_scripts/cdpm_default.launch.py
"""
import importlib.util
import json
import sys
import types


class Recorded:
    """Any launch object: its constructor's arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def stand_ins():
    names = {
        "launch": ["LaunchDescription"],
        "launch.actions": ["DeclareLaunchArgument", "EmitEvent", "RegisterEventHandler",
                           "ExecuteProcess"],
        "launch.event_handlers": ["OnProcessExit"],
        "launch.events": ["Shutdown"],
        "launch.substitutions": ["LaunchConfiguration"],
        "launch_ros.actions": ["Node"],
    }
    for module, classes in names.items():
        stub = types.ModuleType(module)
        for cls in classes:
            setattr(stub, cls, type(cls, (Recorded,), {}))
        sys.modules[module] = stub
    sys.modules.setdefault("launch_ros", types.ModuleType("launch_ros"))
    return sys.modules


def value(v, defaults):
    if type(v).__name__ == "LaunchConfiguration":
        name = v.args[0]
        return {"configuration": name, "default": defaults.get(name)}
    if isinstance(v, list):
        return [value(x, defaults) for x in v]
    return v


def main():
    modules = stand_ins()
    spec = importlib.util.spec_from_file_location("launch_file", sys.argv[1])
    launch_file = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch_file)
    description = launch_file.generate_launch_description()
    assert isinstance(description, modules["launch"].LaunchDescription)
    actions = description.args[0]
    defaults = {a.args[0]: a.kwargs.get("default_value") for a in actions
                if type(a).__name__ == "DeclareLaunchArgument"}
    nodes, exits = [], []
    for action in actions:
        kind = type(action).__name__
        if kind == "Node":
            k = action.kwargs
            parameters = {}
            for block in k.get("parameters", []):
                parameters.update({n: value(v, defaults) for n, v in block.items()})
            nodes.append({"package": k.get("package"), "executable": k.get("executable"),
                          "namespace": k.get("namespace"), "parameters": parameters})
        elif kind == "RegisterEventHandler":
            handler = action.args[0]
            target = handler.kwargs.get("target_action")
            shuts_down = any(type(e).__name__ == "EmitEvent"
                             and type(e.kwargs.get("event")).__name__ == "Shutdown"
                             for e in handler.kwargs.get("on_exit", []))
            exits.append({"process": target.kwargs.get("executable") if target else None,
                          "shuts_down": shuts_down})
        elif kind != "DeclareLaunchArgument":
            nodes.append({"unknown_action": kind})
    print(json.dumps({"nodes": nodes, "on_exit": exits}))


if __name__ == "__main__":
    main()
