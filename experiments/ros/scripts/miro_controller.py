#!/usr/bin/python3
"""A controller written like the published node (its topics and types only, the robot name from
MIRO_ROBOT_NAME): body_pose and reward_value in, control/cmd_vel out, the sonar for the wall. It
heads for the goal square of the water-maze task and stops when reward_value says it is there.
Used by experiments/ros/controller.launch and tests/ros/ros_test.py (case rospy)."""
import math
import os
import sys
import threading

import rospy
from geometry_msgs.msg import Pose2D, TwistStamped
from sensor_msgs.msg import Range
from std_msgs.msg import UInt8


class Controller:
    def __init__(self):
        rospy.init_node("miro_controller")
        base = "/" + os.getenv("MIRO_ROBOT_NAME", "miro")
        self.goal = (float(rospy.get_param("~goal_x", 0.0)), float(rospy.get_param("~goal_y", 0.7)))
        self.pose, self.sonar, self.reward, self.poses = (0.0, 0.0, 0.0), 1.0, 0, 0
        self.cv = threading.Condition()
        rospy.Subscriber(base + "/sensors/body_pose", Pose2D, self.on_pose, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber(base + "/sensors/sonar", Range, self.on_sonar, queue_size=5, tcp_nodelay=True)
        rospy.Subscriber(base + "/reward_value", UInt8, self.on_reward, queue_size=5, tcp_nodelay=True)
        self.pub = rospy.Publisher(base + "/control/cmd_vel", TwistStamped, queue_size=0, tcp_nodelay=True)

    def on_pose(self, m):
        with self.cv:
            # theta in [-pi, pi] as the MiRo reports it, used in [0, 2pi) as the published node does
            self.pose = (m.x, m.y, m.theta + 2 * math.pi if m.theta < 0 else m.theta)
            self.poses += 1
            self.cv.notify_all()

    def on_sonar(self, m):
        self.sonar = m.range

    def on_reward(self, m):
        self.reward = m.data

    def command(self, v, w):
        """One command, then the next pose (one control period in lockstep, or in real time)."""
        with self.cv:
            seen = self.poses
            msg = TwistStamped()
            msg.header.stamp = rospy.Time.now()
            msg.twist.linear.x, msg.twist.angular.z = v, w
            self.pub.publish(msg)
            if not self.cv.wait_for(lambda: self.poses > seen or rospy.is_shutdown(), timeout=5.0):
                rospy.logfatal("controller: no body_pose after a command for 5 s")
                sys.exit(1)

    def main(self):
        t0 = rospy.Time.now()
        while self.pub.get_num_connections() == 0 or self.poses == 0:  # the robot is there
            if (rospy.Time.now() - t0).to_sec() > 30 or rospy.is_shutdown():
                rospy.logfatal("controller: no robot")
                sys.exit(1)
            rospy.sleep(0.05) if not rospy.get_param("/use_sim_time", False) else __import__("time").sleep(0.05)
        for _ in range(20000):  # 200 s of control periods at most
            if self.reward == 1:
                self.command(0.0, 0.0)
                print("controller: reached the goal at t = %.2f s simulated (pose %.3f, %.3f)" %
                      (rospy.Time.now().to_sec(), self.pose[0], self.pose[1]), flush=True)
                return 0
            x, y, th = self.pose
            if self.sonar < 0.03:  # the wall: back up and turn, as the published node does
                for _ in range(100):
                    self.command(-0.1, 0.0)
                for _ in range(150):
                    self.command(0.0, 2.0)
                continue
            bearing = math.atan2(self.goal[1] - y, self.goal[0] - x)
            err = math.atan2(math.sin(bearing - th), math.cos(bearing - th))
            self.command(0.2, 1.0 * err)
        print("controller: no goal within 200 s", flush=True)
        return 1


if __name__ == "__main__":
    sys.exit(Controller().main())
