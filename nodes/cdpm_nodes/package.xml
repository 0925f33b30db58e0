<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- A colcon package built by colcon-ros-cargo (cargo-ament-build); its Rust dependencies are
     Cargo's, in Cargo.toml, so none is listed here: docs/colcon.md. -->
<package format="3">
  <name>cdpm_nodes</name>
  <version>0.1.0</version>
  <description>The cdpm graph's nodes: trajectory, collision monitor, reconfiguration, kinematics, tension and the simulated plant, each a thin DDS layer over a pure tick</description>
  <maintainer email="cdpm@example.invalid">cdpm maintainers</maintainer>
  <license>Apache-2.0</license>

  <export>
    <build_type>ament_cargo</build_type>
  </export>
</package>
