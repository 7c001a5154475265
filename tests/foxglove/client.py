"""A Foxglove WebSocket protocol client (foxglove.websocket.v1), written from
the protocol's specification on the `websockets` package, independent of
mmt's server: it connects, reads the server's info and channels, subscribes
to every channel, decodes each Message Data frame (opcode 1, uint32
subscription id, uint64 stamp, little-endian, then the JSON payload) until
the server closes the stream, and prints a JSON summary on stdout.

usage: client.py ws://HOST:PORT
"""

import json
import struct
import sys

from websockets.sync.client import connect

PROTOCOL = "foxglove.websocket.v1"


def main(url):
    summary = {"topics": {}}
    with connect(url, subprotocols=[PROTOCOL], open_timeout=10) as ws:
        summary["subprotocol"] = ws.subprotocol
        info = json.loads(ws.recv(timeout=10))
        if info.get("op") != "serverInfo":
            raise SystemExit(f"first message is not serverInfo: {info}")
        summary["server"] = info.get("name")
        advertise = json.loads(ws.recv(timeout=10))
        if advertise.get("op") != "advertise":
            raise SystemExit(f"second message is not advertise: {advertise}")
        channels = {c["id"]: c for c in advertise["channels"]}
        by_subscription = {}
        subscriptions = []
        for n, (cid, c) in enumerate(sorted(channels.items())):
            by_subscription[n] = c
            subscriptions.append({"id": n, "channelId": cid})
            json.loads(c["schema"])  # every schema is JSON
            summary["topics"][c["topic"]] = {
                "schemaName": c["schemaName"],
                "encoding": c["encoding"],
                "count": 0,
                "first": None,
                "stamps_increase": True,
                "last_stamp": None,
            }
        ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))
        for frame in ws:
            if isinstance(frame, str):
                continue
            if frame[0] != 1:
                raise SystemExit(f"unknown binary opcode {frame[0]}")
            sub, stamp = struct.unpack_from("<IQ", frame, 1)
            message = json.loads(frame[13:].decode("utf-8"))
            t = summary["topics"][by_subscription[sub]["topic"]]
            t["count"] += 1
            if t["first"] is None:
                t["first"] = message
                t["first_stamp"] = stamp
            if t["last_stamp"] is not None and stamp < t["last_stamp"]:
                t["stamps_increase"] = False
            t["last_stamp"] = stamp
            # The 3D view's world objects arrive once a second; keep one.
            if by_subscription[sub]["topic"] == "/foxglove/scene":
                ids = [e["id"] for e in message["entities"]]
                if any(i.startswith("world/") for i in ids):
                    t["world"] = message
    print(json.dumps(summary))


if __name__ == "__main__":
    main(sys.argv[1])
