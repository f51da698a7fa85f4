"""Latency of the arm's bus on loopback: ArmCommand published -> applied, RobotState jitter.

Runs robot_sim (``RobotSimService`` with ``--arm physical``, in a thread of this process,
so both ends read one monotonic clock) on a loopback Zenoh peer, and a commander on a second
session that answers every RobotState with an ArmCommand (a hold at the reported pose, as
an executor streams at 20 Hz). Prints the p50/p99/max of the time from ``put`` to the
command being applied between two physics steps, and the jitter of the RobotState arrivals
(|interval - 50 ms / rate|). Targets: p99 <= 5 ms each.

    python bench/arm_bus.py [--rate 1] [--seconds 15]
"""

from __future__ import annotations

import argparse
import socket
import threading
import time

import numpy as np
from pam_robot_sim_service.config import RobotSimConfig
from pam_robot_sim_service.service import RobotSimService

from pam.bus import keys
from pam.bus.session import ZenohConfig, open_session, publish, subscribe
from pam.v1 import robot_pb2

PERIOD_S = 0.05  # the arm's control period, simulated seconds


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _pct(values: list[float]) -> str:
    a = np.array(values) * 1e3
    return f"p50 {np.percentile(a, 50):6.2f} ms  p99 {np.percentile(a, 99):6.2f} ms  max {a.max():6.2f} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=1.0, help="simulated s per wall s")
    ap.add_argument("--seconds", type=float, default=15.0, help="wall seconds to measure")
    ap.add_argument("--verbose", action="store_true", help="print every interval (ms)")
    args = ap.parse_args()
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    cfg = RobotSimConfig(
        rate=args.rate, arm="physical", perception="perfect", zenoh=ZenohConfig(listen=(endpoint,))
    )
    service = RobotSimService(cfg)
    runner = threading.Thread(target=service.run, daemon=True)
    runner.start()
    sent: dict[int, float] = {}
    arrivals: list[float] = []
    seq = [0]
    with open_session(ZenohConfig(connect=(endpoint,))) as session:
        key = keys.ARM_COMMAND.key(cfg.robot)

        def answer(state: robot_pb2.RobotState) -> None:
            arrivals.append(time.monotonic())
            seq[0] += 1
            cmd = robot_pb2.ArmCommand(ee_target=state.ee_pose, gripper_width=0.08, seq=seq[0])
            sent[seq[0]] = time.monotonic()
            publish(session, key, cmd)

        sub = subscribe(session, keys.ARM_STATE.key(cfg.robot), robot_pb2.RobotState, answer)
        t_end = time.monotonic() + args.seconds
        while time.monotonic() < t_end:
            time.sleep(0.1)
        sub.undeclare()
        service.stop.set()
        runner.join(10)
    applied = list(service._arm.applied) if service._arm is not None else []
    latency = [t - sent[s] for s, t in applied if s in sent]
    nominal = PERIOD_S / args.rate
    jitter = [abs(b - a - nominal) for a, b in zip(arrivals[5:], arrivals[6:], strict=False)]
    if args.verbose:
        print(np.round(np.diff(arrivals) * 1e3, 1).tolist())
    print(f"rate {args.rate:g}x, {len(arrivals)} RobotStates, {len(latency)} commands applied")
    print(f"ArmCommand published -> applied: {_pct(latency)}")
    print(f"RobotState jitter (|interval - {nominal * 1e3:.0f} ms|): {_pct(jitter)}")
    ok = np.percentile(latency, 99) <= 5e-3 and np.percentile(jitter, 99) <= 5e-3
    print(f"targets p99 <= 5 ms: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
