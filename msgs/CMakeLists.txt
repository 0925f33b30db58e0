cmake_minimum_required(VERSION 3.8)
project(cdpm_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/WinchCommand.msg"
  "msg/RailCommand.msg"
  "msg/CableTensions.msg"
  "msg/ClearancePair.msg"
  "msg/Clearance.msg"
  "msg/ReconfigurationEvent.msg"
  "msg/MotionHold.msg"
  "msg/HumanJoint.msg"
  "msg/HumanLimb.msg"
  "msg/HumanSkeleton.msg"
  "msg/HumanSkeletonArray.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
