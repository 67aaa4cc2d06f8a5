<?xml version="1.0"?>
<!-- A ROS package only so that roslaunch finds the nodes: ROS_PACKAGE_PATH=experiments/ros (docs/ros.md). -->
<package format="2">
  <name>revreplay_ros</name>
  <version>0.4.0</version>
  <description>revreplay's ROS link: ros-robot, ros-run and a rospy controller written like the published node</description>
  <maintainer email="revreplay@localhost">revreplay</maintainer>
  <license>MIT</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
</package>
