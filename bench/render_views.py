"""What one robot_sim render costs per frame (``--render``), view by view, in-process.

Plays Scenario A's day 1 with the physical arm carrying T1 (as ``bench/live_arm.py``) and,
at every tick, poses the render scene the two ways robot_sim does (the kinematic arm after
the world's gripper, ``--arm scripted``; the physical arm's MuJoCo state,
``pam.sim.scene_mirror``, ``--arm physical``), renders left_back, right_back and wrist and
JPEG-encodes each (``pam_robot_sim_service.wire.jpeg_frame``). Prints the median and p90
milliseconds of each step per size: the wrist view's cost is what ``--no-wrist`` saves.

    python bench/render_views.py [--sizes 320x240,640x480] [--ticks 100]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

import numpy as np

from pam.opengl import choose_platform


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="320x240,640x480")
    ap.add_argument("--ticks", type=int, default=100, help="ticks rendered per size")
    args = ap.parse_args()
    choose_platform()
    from pam_robot_sim_service.wire import jpeg_frame

    from pam.sim.desk import DeskSim
    from pam.sim.live_arm import LiveArm
    from pam.sim.routine import load_routine
    from pam.sim.scene import DeskScene
    from pam.sim.scene_mirror import SceneMirror

    routine = load_routine("scenario_a")
    sim = DeskSim(routine, seed=0, day=1)
    sim.step()
    arm = LiveArm(sim)
    while sim.time < 9.5:
        sim.step()
    skill = arm.skill("cereal", "next to the person")
    arm.after_period = lambda: arm.act(skill) if skill.outcome is None else None
    print(
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}"
    )
    for size in args.sizes.split(","):
        w, h = (int(v) for v in size.split("x"))
        scene = DeskScene(routine.objects, w, h)
        ms = _measure(sim, arm, scene, SceneMirror(scene, arm.model), jpeg_frame, args.ticks)
        scene.close()
        print(f"{size}: median / p90 ms per frame over {args.ticks} ticks")
        for name, xs in ms.items():
            print(f"  {name:30s} {np.median(xs):7.2f} {np.percentile(xs, 90):7.2f}")
        wrist = np.median(ms["render wrist"]) + np.median(ms["jpeg wrist"])
        total = sum(np.median(xs) for n, xs in ms.items() if not n.startswith("pose: kin"))
        print(
            f"  wrist view (render + JPEG): {wrist:.2f} ms of {total:.2f} ms per frame (physical arm)"
        )


def _measure(sim, arm, scene, mirror, jpeg_frame, ticks: int) -> dict[str, list[float]]:
    """Milliseconds of each step, once per tick for ``ticks`` ticks of the day."""
    ms: dict[str, list[float]] = defaultdict(list)
    for _ in range(ticks):
        sim.step()
        t0 = time.perf_counter()
        scene.update(sim.world)
        t1 = time.perf_counter()
        mirror.apply(sim.world, arm.data)
        t2 = time.perf_counter()
        ms["pose: kinematic arm"].append((t1 - t0) * 1e3)
        ms["pose: physical arm (mirror)"].append((t2 - t1) * 1e3)
        for view in ("left_back", "right_back", "wrist"):
            t0 = time.perf_counter()
            rgb = scene.render_wrist() if view == "wrist" else scene.render(view)
            t1 = time.perf_counter()
            jpeg_frame(rgb, view, 1, 0.0, 0, 85)
            t2 = time.perf_counter()
            ms[f"render {view}"].append((t1 - t0) * 1e3)
            ms[f"jpeg {view}"].append((t2 - t1) * 1e3)
    return ms


if __name__ == "__main__":
    main()
