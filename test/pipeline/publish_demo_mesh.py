#!/usr/bin/python3
"""Publishes a closed ellipsoid fluid_in_video/Mesh with a rigid rotation velocity field on
/fiv/object_mesh (half the vertices marked visible) and a floor quad on /fiv/background/mesh, at
2 Hz, for rviz screenshots (docs/rviz.png) before the stages publish meshes."""
import math

import rospy
from fluid_in_video.msg import Mesh


def ellipsoid(c, r, n_lat=24, n_lon=48):
    pos, vel, vis, tri = [], [], [], []
    for i in range(n_lat + 1):
        th = math.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * math.pi * j / n_lon
            x = c[0] + r[0] * math.sin(th) * math.cos(ph)
            y = c[1] + r[1] * math.cos(th)
            z = c[2] + r[2] * math.sin(th) * math.sin(ph)
            pos += [x, y, z]
            vel += [-(z - c[2]) * 1.0, 0.0, (x - c[0]) * 1.0]  # rotation about the vertical (y) axis, 1 rad/s
            vis.append(1 if z < c[2] else 0)  # the camera-facing half is "measured"
    for i in range(n_lat):
        for j in range(n_lon):
            a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
            c2, d = a + n_lon, b + n_lon
            tri += [a, c2, b, b, c2, d]
    return pos, vel, bytes(vis), tri


def main():
    rospy.init_node("publish_demo_mesh")
    obj = rospy.Publisher("/fiv/object_mesh", Mesh, queue_size=2)
    bg = rospy.Publisher("/fiv/background/mesh", Mesh, queue_size=1, latch=True)
    floor = Mesh()
    floor.header.frame_id = "stereo_left_optical"
    floor.positions = [-2, 1.2, 1, 2, 1.2, 1, -2, 1.2, 5, 2, 1.2, 5, -2, -1.5, 5, 2, -1.5, 5]
    floor.triangles = [0, 1, 2, 1, 3, 2, 2, 3, 4, 3, 5, 4]
    bg.publish(floor)
    pos, vel, vis, tri = ellipsoid((0.0, 0.3, 2.5), (0.35, 0.7, 0.3))
    rate = rospy.Rate(2)
    while not rospy.is_shutdown():
        m = Mesh()
        m.header.frame_id = "stereo_left_optical"
        m.header.stamp = rospy.Time.now()
        m.positions, m.velocities, m.visible, m.triangles = pos, vel, vis, tri
        obj.publish(m)
        floor.header.stamp = m.header.stamp
        rate.sleep()


if __name__ == "__main__":
    main()
