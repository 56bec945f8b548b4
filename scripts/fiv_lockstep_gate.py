#!/usr/bin/python3
"""fiv_lockstep_gate: the lockstep player's ack once a frame is through the video writer AND
through every stage named in ~stages (offline runs of pipeline.launch input:=multicam|pointcloud).

Why: the player releases the next frame when its wait topic carries the frame's stamp. The
writer's ack alone gates only what the compositor waits for (the foreground depth of the stereo
stage; the fluid once it has published). A stage that publishes nothing for some frames (the
visual hull on background frames) or is the first slow one (completion before the fluid's first
output) is then outrun: measured on a 43-frame multicam bag, the player played every frame in
~14 s while the visual hull was still building its background model; 8 frame sets were lost in
its subscriber queues, the hull published 2 meshes after the launch had ended and the fluid
never ran. With this gate the player also waits for the stage's stats report of the frame
(fiv::StageReporter: done or dropped, so frames without output count too). Stages that report
only some frames (the fluid: once per object mesh) go in ~stages_once_active: they hold a frame
back only once active, i.e. after their first report or after the first frame that a stage of
~stages completed (frames_processed grew: it published a mesh), so that the last frames of the
bag get their fluid before the player ends the launch (measured: gating on the hull only, the
fluid simulated 1 of the 3 hull meshes before the launch ended; its first step took 2.1 s).

Private parameters:
  stages       space separated stage names of stats (the pipeline namespace's; e.g. "visual_hull"); empty = writer only
  stages_once_active  stage names that count only after their first report (e.g. "fluid")
  base_topic   the writer's ack (std_msgs/Header; default fiv_video_writer/written)
Publishes ~ack (std_msgs/Header): the newest stamp that the writer and every stage have reached.
"""
import threading

import rospy
from std_msgs.msg import Header

from fluid_in_video.msg import StageStats  # generated in the devel space


class Gate:
    def __init__(self):
        self.stages = rospy.get_param("~stages", "").split()
        base = rospy.get_param("~base_topic", "fiv_video_writer/written")
        self.lock = threading.Lock()
        self.base = None
        self.reached = {s: None for s in self.stages}
        self.once_active = {s: None for s in rospy.get_param("~stages_once_active", "").split() if s not in self.reached}
        self.processed = {s: 0 for s in self.stages}
        self.last = None
        self.pub = rospy.Publisher("~ack", Header, queue_size=100)
        self.sub_base = rospy.Subscriber(base, Header, self.on_base, queue_size=100)
        self.sub_stats = rospy.Subscriber("stats", StageStats, self.on_stats, queue_size=1000)
        rospy.loginfo("fiv_lockstep_gate: ack = %s and stats of [%s], once active [%s]", base, " ".join(self.stages),
                      " ".join(self.once_active))

    def on_base(self, msg):
        with self.lock:
            if self.base is None or msg.stamp > self.base:
                self.base = msg.stamp
            self.update()

    def on_stats(self, msg):
        table = self.reached if msg.stage in self.reached else self.once_active if msg.stage in self.once_active else None
        if table is None:
            return
        with self.lock:
            if msg.stage in self.processed and msg.frames_processed > self.processed[msg.stage]:
                self.processed[msg.stage] = msg.frames_processed
                for name, v in self.once_active.items():
                    if v is None:
                        self.once_active[name] = rospy.Time(0)  # active, nothing reported yet: holds back
            have = table[msg.stage]
            if have is None or msg.header.stamp > have:
                table[msg.stage] = msg.header.stamp
            self.update()

    def update(self):
        if self.base is None or any(v is None for v in self.reached.values()):
            return
        stamp = min([self.base] + list(self.reached.values()) + [v for v in self.once_active.values() if v is not None])
        if self.last is not None and stamp <= self.last:
            return
        self.last = stamp
        self.pub.publish(Header(stamp=stamp))


def main():
    rospy.init_node("fiv_lockstep_gate")
    Gate()
    rospy.spin()


if __name__ == "__main__":
    main()
