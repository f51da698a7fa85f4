"""Frame latency between two processes on loopback Zenoh: raw RGB vs JPEG, with and without
shared memory.

Two views of 640x480 at 30 fps (60 frames/s) go from a publisher process to a subscriber
process (peers, explicit loopback endpoints, multicast off). Each frame carries its send time
(CLOCK_MONOTONIC, shared by processes on Linux) in the attachment. Modes:

* ``raw``           RGB8 in a pam.v1.Frame (921,600 B a view), Zenoh SHM disabled (TCP copy)
* ``raw-shm``       the same with Zenoh's default config (SHM on, implicit transport optimisation)
* ``raw-shm-zc``    the RGB bytes written straight into a Zenoh SHM buffer (no protobuf copy)
* ``jpeg``          JPEG q85 in a pam.v1.Frame (encoded in the publisher, decoded in the
                    subscriber, both counted in their CPU), SHM disabled

Prints, per mode: latency p50/p99 (ms), delivered frames/s and MB/s, and CPU per process
(% of one core, user+system). Usage: ``python bench/frame_latency.py [--seconds 5]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import socket
import subprocess
import sys
import time

MODES = ("raw", "raw-shm", "raw-shm-zc", "jpeg")
W, H, FPS, VIEWS = 640, 480, 30.0, ("left_back", "right_back")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _config(mode: str, listen: str | None, connect: str | None):
    import zenoh

    cfg = zenoh.Config()
    cfg.insert_json5("mode", '"peer"')
    cfg.insert_json5("scouting/multicast/enabled", "false")
    cfg.insert_json5("transport/shared_memory/enabled", json.dumps(mode.startswith("raw-shm")))
    if listen:
        cfg.insert_json5("listen/endpoints", json.dumps([listen]))
    if connect:
        cfg.insert_json5("connect/endpoints", json.dumps([connect]))
    return cfg


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _images():
    """Two realistic 640x480 views (rendered desk scene when MuJoCo can render, else noise)."""
    import numpy as np

    try:
        os.environ.setdefault("MUJOCO_GL", "egl")
        from pam.sim.desk import DeskSim
        from pam.sim.routine import load_routine
        from pam.sim.scene import DeskScene

        routine = load_routine("scenario_a")
        sim = DeskSim(routine, seed=1)
        for _ in range(300):
            sim.step()
        scene = DeskScene(routine.objects, W, H)
        scene.update(sim.world)
        left, right, _ = scene.render_pair()
        scene.close()
        return left, right
    except Exception:  # no renderer: textured noise keeps JPEG sizes plausible
        rng = np.random.default_rng(0)
        base = rng.integers(0, 255, (H // 8, W // 8, 3), dtype=np.uint8)
        img = np.kron(base, np.ones((8, 8, 1), dtype=np.uint8))
        return img, img[:, ::-1].copy()


def publisher(mode: str, connect: str, seconds: float) -> None:
    import cv2
    import numpy as np
    import zenoh

    from pam.v1 import common_pb2, perception_pb2

    left, right = _images()
    with zenoh.open(_config(mode, None, connect)) as s:
        while not [r for r in s.liveliness().get("bench/ready", timeout=0.5) if r.ok]:
            pass
        pubs = {v: s.declare_publisher(f"bench/{v}") for v in VIEWS}
        provider = None
        if mode == "raw-shm-zc":
            from zenoh.shm import BlockOn, GarbageCollect, ShmProvider

            provider = ShmProvider.default_backend(64 * 1024 * 1024)
            policy = BlockOn(GarbageCollect())
        cpu0, t0, seq = _cpu(), time.monotonic(), 0
        while (now := time.monotonic()) - t0 < seconds:
            for view, img in zip(VIEWS, (left, right), strict=True):
                frame = np.roll(img, seq % W, axis=1)  # a new image every frame
                sent = time.monotonic_ns()
                att = json.dumps({"t": sent, "seq": seq}).encode()
                if provider is not None:
                    buf = provider.alloc(frame.nbytes, policy=policy)
                    buf[:] = frame.tobytes()
                    pubs[view].put(buf, attachment=att)
                    continue
                if mode == "jpeg":
                    ok, enc = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, 85])
                    data, encoding = enc.tobytes(), perception_pb2.IMAGE_ENCODING_JPEG
                else:
                    data, encoding = frame.tobytes(), perception_pb2.IMAGE_ENCODING_RGB8
                msg = perception_pb2.Frame(
                    time=common_pb2.SimTime(day=1, t_s=now - t0),
                    view=view,
                    width=W,
                    height=H,
                    encoding=encoding,
                    data=data,
                    seq=seq,
                )
                pubs[view].put(msg.SerializeToString(), attachment=att)
            seq += 1
            time.sleep(max(0.0, t0 + seq / FPS - time.monotonic()))
        cpu = _cpu() - cpu0
        s.put("bench/done", b"")
        print(json.dumps({"pub_cpu": cpu / (time.monotonic() - t0), "sent": seq * 2}), flush=True)


def subscriber(mode: str, listen: str) -> None:
    import threading

    import cv2
    import numpy as np
    import zenoh

    from pam.v1 import perception_pb2

    lat: list[float] = []
    nbytes = [0]
    shm = [0]
    done = threading.Event()
    first = [0.0]

    def on_frame(sample: zenoh.Sample) -> None:
        recv = time.monotonic_ns()
        meta = json.loads(sample.attachment.to_bytes())
        if sample.payload.as_shm() is not None:
            shm[0] += 1
        data = sample.payload.to_bytes()
        if mode == "raw-shm-zc":
            np.frombuffer(data, np.uint8).reshape(H, W, 3)
        else:
            msg = perception_pb2.Frame()
            msg.ParseFromString(data)
            if mode == "jpeg":
                cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
        if not first[0]:
            first[0] = time.monotonic()
        nbytes[0] += len(data)
        lat.append((recv - meta["t"]) / 1e6)

    with zenoh.open(_config(mode, listen, None)) as s:
        subs = [s.declare_subscriber(f"bench/{v}", on_frame) for v in VIEWS]
        end = s.declare_subscriber("bench/done", lambda _: done.set())
        cpu0 = _cpu()
        token = s.liveliness().declare_token("bench/ready")
        done.wait(120)
        elapsed = time.monotonic() - (first[0] or time.monotonic())
        cpu = _cpu() - cpu0
        token.undeclare()
        for sub in (*subs, end):
            sub.undeclare()
    lat.sort()
    n = len(lat)
    print(
        json.dumps(
            {
                "received": n,
                "p50_ms": lat[n // 2] if n else None,
                "p99_ms": lat[min(n - 1, int(n * 0.99))] if n else None,
                "fps": n / elapsed if elapsed else 0.0,
                "MBps": nbytes[0] / elapsed / 1e6 if elapsed else 0.0,
                "sub_cpu": cpu / elapsed if elapsed else 0.0,
                "shm_samples": shm[0],
                "bytes_per_frame": nbytes[0] / n if n else 0,
            }
        ),
        flush=True,
    )


def run_mode(mode: str, seconds: float) -> dict:
    port = _free_port()
    ep = f"tcp/127.0.0.1:{port}"
    me = [sys.executable, __file__]
    sub = subprocess.Popen(
        [*me, "--role", "sub", "--mode", mode, "--ep", ep], stdout=subprocess.PIPE, text=True
    )
    pub = subprocess.Popen(
        [*me, "--role", "pub", "--mode", mode, "--ep", ep, "--seconds", str(seconds)],
        stdout=subprocess.PIPE,
        text=True,
    )
    pub_out, _ = pub.communicate(timeout=seconds + 120)
    sub_out, _ = sub.communicate(timeout=60)
    return {
        "mode": mode,
        **json.loads(pub_out.strip().splitlines()[-1]),
        **json.loads(sub_out.strip().splitlines()[-1]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--role", choices=("pub", "sub"))
    ap.add_argument("--mode", choices=MODES)
    ap.add_argument("--ep")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--modes", default=",".join(MODES))
    args = ap.parse_args()
    if args.role == "pub":
        return publisher(args.mode, args.ep, args.seconds)
    if args.role == "sub":
        return subscriber(args.mode, args.ep)
    print(f"two {W}x{H} views at {FPS:.0f} fps, {args.seconds:.0f} s per mode, loopback peers")
    head = f"{'mode':<11} {'p50 ms':>7} {'p99 ms':>7} {'fps':>6} {'MB/s':>7} {'KB/frame':>9} {'pub CPU':>8} {'sub CPU':>8} {'shm':>5}"
    print(head)
    for mode in args.modes.split(","):
        r = run_mode(mode, args.seconds)
        print(
            f"{mode:<11} {r['p50_ms']:7.2f} {r['p99_ms']:7.2f} {r['fps']:6.1f} {r['MBps']:7.1f}"
            f" {r['bytes_per_frame'] / 1e3:9.1f} {100 * r['pub_cpu']:7.0f}% {100 * r['sub_cpu']:7.0f}%"
            f" {r['shm_samples']:>5}"
        )


if __name__ == "__main__":
    main()
