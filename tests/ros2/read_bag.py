"""Reads a ROS 2 bag with rosbags (independent of mmt), deserialises every
message of every topic with the message definitions the bag carries, and
prints a JSON summary: per topic its type, count, and the first message's
fields that the test compares with mmt's own log."""

import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

bag = Path(sys.argv[1])
summary = {}
with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
    for connection, stamp, raw in reader.messages():
        msg = reader.deserialize(raw, connection.msgtype)
        entry = summary.setdefault(
            connection.topic, {"type": connection.msgtype, "count": 0}
        )
        entry["count"] += 1
        if entry["count"] > 1:
            continue
        entry["stamp"] = stamp
        if hasattr(msg, "header"):
            entry["frame_id"] = msg.header.frame_id
            entry["header_ns"] = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        if hasattr(msg, "wrench"):
            f = msg.wrench.force
            entry["force"] = [f.x, f.y, f.z]
        if hasattr(msg, "pose"):
            p = msg.pose.position
            entry["position"] = [p.x, p.y, p.z]
        if hasattr(msg, "twist"):
            v = msg.twist.linear
            entry["velocity"] = [v.x, v.y, v.z]
        if hasattr(msg, "transforms"):
            entry["children"] = [t.child_frame_id for t in msg.transforms]
            entry["parents"] = [t.header.frame_id for t in msg.transforms]
        if hasattr(msg, "data"):
            entry["data"] = msg.data
print(json.dumps(summary))
