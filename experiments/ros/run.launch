<!-- revreplay's network on revreplay's robot over ROS, in lockstep (docs/ros.md): the trials equal
     `revreplay run` with the same options. ROS_PACKAGE_PATH=experiments/ros REVREPLAY_BIN=build/revreplay
     roslaunch experiments/ros/run.launch out:=/tmp/ros_run [robot:=miro] [body:=ode|kinematic] [options:="..."] -->
<launch>
  <arg name="robot" default="$(optenv MIRO_ROBOT_NAME miro)"/>
  <arg name="body" default="ode"/>
  <arg name="out"/>
  <arg name="options" default="--experiments 1 --trials 5"/>
  <param name="use_sim_time" value="true"/>
  <node pkg="revreplay_ros" type="revreplay_node" name="$(arg robot)_robot" output="screen"
        args="ros-robot --clock lockstep --robot-name $(arg robot) --body $(arg body)"/>
  <node pkg="revreplay_ros" type="revreplay_node" name="network" output="screen" required="true"
        args="ros-run --mode lockstep --robot-name $(arg robot) --body $(arg body) --out $(arg out) --force $(arg options)"/>
</launch>
