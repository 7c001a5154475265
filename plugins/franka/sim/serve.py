"""Serve franka-sim on loopback for mmt's Franka driver tests and rehearsals.

    python serve.py --port 1337 [--enforce] [--torque-rate-limit NM_PER_S]

Binds 127.0.0.1 only (franka-sim's own command line binds every interface),
serves the mesh-free FR3 beside this file unless $FR3_MJCF names another,
runs without the gripper server, and with --enforce aborts a motion on the
communication-constraint and motion-limit violations a real control box
aborts on. --torque-rate-limit lowers the robot's torque-rate threshold
(1000 Nm/s per joint on an FR3) so that a test can make the robot reject
commands that a real arm would accept. Prints "ready <port>" once listening.
"""

import argparse
import logging
import os
import pathlib
import signal
import sys
import threading
import time

HERE = pathlib.Path(__file__).resolve().parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--port", type=int, default=1337)
    parser.add_argument("--enforce", action="store_true")
    parser.add_argument("--torque-rate-limit", type=float, default=None)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    os.environ.setdefault("FR3_MJCF", str(HERE / "fr3_meshfree.xml"))

    import franka_sim.limits.checker as checker
    from franka_sim import FrankaSimServer

    if args.torque_rate_limit is not None:
        checker.MAX_TORQUE_RATE = tuple(args.torque_rate_limit for _ in range(7))

    server = FrankaSimServer(
        host="127.0.0.1",
        port=args.port,
        enable_gripper=False,
        enforce_comm_constraints=args.enforce,
        enforce_motion_limits=args.enforce,
    )
    signal.signal(signal.SIGTERM, lambda *_: os._exit(0))
    thread = threading.Thread(target=server.start, daemon=True)
    thread.start()
    # Ready once the listener is bound and the physics steps. Not by
    # connecting: the server's listen queue is one deep, so a probe of ours
    # could crowd out the client's own first connection.
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and thread.is_alive():
        if server.server_socket is not None and getattr(server.physics_sim, "running", False):
            break
        time.sleep(0.02)
    else:
        print("franka-sim did not start listening", file=sys.stderr, flush=True)
        return 1
    print(f"ready {args.port}", flush=True)
    thread.join()
    return 0


if __name__ == "__main__":
    sys.exit(main())
