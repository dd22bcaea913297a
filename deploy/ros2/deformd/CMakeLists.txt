# ROS 2 interface package for deformd's own types. Build it in a colcon workspace:
#   mkdir -p ~/ws/src && cp -r deploy/ros2/deformd ~/ws/src/ && cd ~/ws && colcon build
# tests/service/ros2_interfaces_test.cc checks that these files mirror idl/deformd/ field for field.
cmake_minimum_required(VERSION 3.8)
project(deformd)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ObjectStatus.msg"
  "msg/ServiceStatus.msg"
  "msg/TrajectorySample.msg"
  "msg/TrajectoryChunk.msg"
  "srv/Plan.srv"
  DEPENDENCIES geometry_msgs std_msgs
)

ament_package()
