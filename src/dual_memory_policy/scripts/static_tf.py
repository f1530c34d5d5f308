#!/usr/bin/env python3
"""A static transform on /tf_static: `static_tf.py X Y Z YAW PARENT CHILD` (m, rad). Debian's ROS
packages have no tf2_ros static_transform_publisher; launch/vehicle.launch uses this for its
map -> odom identity."""
import math
import sys
from typing import List

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped


def main(argv: List[str]) -> int:
    args = rospy.myargv(argv)[1:]
    if len(args) != 6:
        print("usage: static_tf.py X Y Z YAW PARENT CHILD", file=sys.stderr)
        return 2
    try:
        x, y, z, yaw = (float(a) for a in args[:4])
    except ValueError as e:
        print(f"static_tf.py: {e}", file=sys.stderr)
        return 2
    rospy.init_node("static_tf", anonymous=True)
    t = TransformStamped()
    t.header.stamp = rospy.Time.now()
    t.header.frame_id, t.child_frame_id = args[4], args[5]
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
    t.transform.rotation.z, t.transform.rotation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    broadcaster = tf2_ros.StaticTransformBroadcaster()  # latched: sent once, kept for late listeners
    broadcaster.sendTransform(t)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
