cmake_minimum_required(VERSION 3.8)
project(leaf_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LeafState.msg"
  "msg/HybridState.msg"
  "msg/ContactEvent.msg"
  "msg/Marker.msg"
  "msg/TrackedMarkers.msg"
  "msg/LeafPose.msg"
  "msg/TrackedLeaves.msg"
  "msg/SampleBlock.msg"
  "msg/ComparisonMetrics.msg"
  "msg/WindSpeed.msg"
  "msg/Heartbeat.msg"
  "srv/SetWind.srv"
  "srv/SetRate.srv"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
