<!-- revreplay's robot in simulated time and a rospy controller written like the published node
     (docs/ros.md). ROS_PACKAGE_PATH=experiments/ros REVREPLAY_BIN=build/revreplay roslaunch
     experiments/ros/controller.launch [clock:=lockstep|rate] [robot:=miro] [body:=kinematic|ode] -->
<launch>
  <arg name="clock" default="lockstep"/>
  <arg name="robot" default="$(optenv MIRO_ROBOT_NAME miro)"/>
  <arg name="body" default="kinematic"/>
  <param name="use_sim_time" value="true"/>
  <env name="MIRO_ROBOT_NAME" value="$(arg robot)"/>
  <node pkg="revreplay_ros" type="revreplay_node" name="$(arg robot)_robot" output="screen"
        args="ros-robot --clock $(arg clock) --robot-name $(arg robot) --body $(arg body)"/>
  <node pkg="revreplay_ros" type="miro_controller.py" name="controller" output="screen" required="true"/>
</launch>
