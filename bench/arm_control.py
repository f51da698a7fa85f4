"""Benchmark of the simulated FR3: physics real-time factor, 20 Hz loop jitter, skill time.

Run: ``MUJOCO_GL=egl PYTHONPATH=src python bench/arm_control.py [--trials 10]``.
Prints figures only; nothing here is asserted by the tests.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from pam.robot.controller import ArmController, ControllerConfig
from pam.robot.osc import OscGains
from pam.robot.policy import Policy
from pam.robot.rollout import ArmLoop
from pam.robot.scene import BOX_HALF, build_seeded_scene, build_test_scene
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, SkillConfig

TASK = "Pick up the box and place it in the green square."


def _pct(values: list[float] | np.ndarray, scale: float = 1e3) -> str:
    v = np.asarray(values) * scale
    return (
        f"p50 {np.percentile(v, 50):.3f}  p95 {np.percentile(v, 95):.3f}  "
        f"p99 {np.percentile(v, 99):.3f}  max {v.max():.3f}"
    )


def _rig(seed: int | None = None, feedforward: bool = False) -> tuple[ArmLoop, PickPlaceSkill]:
    scene = build_test_scene() if seed is None else build_seeded_scene(seed)
    config = ControllerConfig(
        workspace=scene.workspace, gains=OscGains(velocity_feedforward=feedforward)
    )
    controller = ArmController(scene.model, scene.data, scene.arm, config)
    loop = ArmLoop(scene.model, scene.data, controller, scene.object_poses)
    loop.physics(50)
    task = PickPlaceTask("box", BOX_HALF, scene.region, TASK)
    return loop, PickPlaceSkill(task, SkillConfig(workspace=scene.workspace))


def real_time_factor(seconds: float, feedforward: bool) -> None:
    loop, _ = _rig(feedforward=feedforward)
    steps = round(seconds / loop.model.opt.timestep)
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(loop.model, loop.data)
    bare = time.perf_counter() - t
    loop, _ = _rig(feedforward=feedforward)
    t = time.perf_counter()
    loop.physics(steps)
    full = time.perf_counter() - t
    dt = loop.model.opt.timestep
    print(f"physics step {dt * 1e3:.1f} ms, {steps} steps ({seconds:.0f} s simulated)")
    print(
        f"  MuJoCo only:          {bare / steps * 1e6:7.1f} us/step, real-time factor {seconds / bare:6.1f}"
    )
    print(
        f"  MuJoCo + OSC (pin):   {full / steps * 1e6:7.1f} us/step, real-time factor {seconds / full:6.1f}"
    )


def paced_jitter(seconds: float, feedforward: bool) -> None:
    """Run the skill paced to the wall clock: one 20 Hz tick every 50 ms of wall time."""
    loop, skill = _rig(seed=0, feedforward=feedforward)
    period = loop.controller.config.control_period
    policy: Policy = skill
    loop.start(policy)
    t_start = time.perf_counter()
    ticks = round(seconds / period)
    for k in range(ticks):
        deadline = t_start + k * period
        while (now := time.perf_counter()) < deadline:
            time.sleep(min(0.001, deadline - now))
        if loop.tick(policy, TASK) is not None:
            loop.start(policy)  # run the skill again from where the box now is
    starts = np.asarray(loop.timing.wall_start)
    late = starts - (t_start + np.arange(len(starts)) * period)
    intervals = np.diff(starts)
    print(f"20 Hz loop paced to wall time, {len(starts)} ticks:")
    print(f"  tick interval (ms):    {_pct(intervals)}  (target {period * 1e3:.0f})")
    print(f"  interval jitter (ms):  {_pct(np.abs(intervals - period))}")
    print(f"  start lateness (ms):   {_pct(late)}")
    print(
        f"  compute per tick (ms): {_pct(loop.timing.tick_s)}  (policy {_pct(loop.timing.policy_s)})"
    )


def skill_trials(trials: int, feedforward: bool) -> None:
    print(f"pick-and-place, {trials} seeded trials:")
    durations, walls, successes = [], [], 0
    for seed in range(trials):
        loop, skill = _rig(seed, feedforward)
        t = time.perf_counter()
        outcome = loop.run(skill, TASK, max_time=40.0)
        wall = time.perf_counter() - t
        successes += outcome.success
        durations.append(outcome.duration)
        walls.append(wall)
        ticks = np.asarray(loop.timing.tick_s)
        print(
            f"  seed {seed}: {'ok  ' if outcome.success else 'FAIL'} {outcome.duration:5.2f} s simulated, "
            f"{wall:5.2f} s wall, compute/tick p50 {np.median(ticks) * 1e3:.2f} ms"
            + ("" if outcome.success else f"  ({outcome.reason})")
        )
    print(
        f"  success {successes}/{trials}; skill duration {np.mean(durations):.2f} s "
        f"(min {np.min(durations):.2f}, max {np.max(durations):.2f}) simulated, "
        f"{np.mean(walls):.2f} s wall each"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=10, help="seeded pick-and-place trials")
    parser.add_argument("--rtf-seconds", type=float, default=10.0, help="simulated s for the RTF")
    parser.add_argument("--paced-seconds", type=float, default=5.0, help="wall s of paced loop")
    parser.add_argument(
        "--feedforward", action="store_true", help="OSC with goal-velocity feedforward"
    )
    args = parser.parse_args()
    print(f"OSC velocity feedforward: {args.feedforward}")
    real_time_factor(args.rtf_seconds, args.feedforward)
    paced_jitter(args.paced_seconds, args.feedforward)
    skill_trials(args.trials, args.feedforward)


if __name__ == "__main__":
    main()
