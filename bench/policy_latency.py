"""Benchmark of System 1 policies: latency per chunk (LeRobot) and per act (the skill).

Run: ``MUJOCO_GL=egl HF_HUB_OFFLINE=1 python bench/policy_latency.py [--chunks 30]
[--checkpoint DIR] [--device cpu]``. Without ``--checkpoint`` it records two skill
demonstrations, trains the tiny ACT for a few CPU steps and times that. It also times the
skill controller's ``act`` over each catalogue task through the executor, plus the render
of the three camera views the LeRobot policy reads. Prints figures only.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from pam.executor.executor import Executor
from pam.executor.interface import skill_factory
from pam.executor.tabletop import build_tabletop
from pam.memory.catalog import builtin_catalog

T2 = "Pick up the milk and place it next to the person."
T6 = "Pick up the used wet wipe and place it in the trash can."


def _pct(values: list[float], scale: float = 1e3, unit: str = "ms") -> str:
    v = np.asarray(values) * scale
    return (
        f"p50 {np.percentile(v, 50):8.3f} {unit}  p99 {np.percentile(v, 99):8.3f} {unit}"
        f"  max {v.max():8.3f} {unit}  (n={len(v)})"
    )


def skill_latency(scenario: str) -> None:
    """The skill's act() per control tick, and the skill's duration, over each task."""
    catalog = builtin_catalog(scenario)
    acts: list[float] = []
    for i, task in enumerate(catalog):
        scene = build_tabletop(scenario, seed=i)
        with Executor(catalog, scene.world, scene.loop, skill_factory(scene.skill_config())) as ex:
            st = ex.dispatch(task.action)
            final = ex.wait(st.task_id, 120)
        acts.extend(scene.loop.timing.policy_s)
        ticks = len(scene.loop.timing.policy_s)
        print(f"  {task.id} {final.phase.value:9s} {ticks / 20:5.1f} s simulated  {task.action}")
        scene.close()
    print(f"skill act per tick ({scenario}):     {_pct(acts)}")


def render_latency(n: int = 50) -> None:
    scene = build_tabletop()
    scene.cameras.render()  # make the renderer
    times = []
    for _ in range(n):
        start = time.perf_counter()
        scene.cameras.render()
        times.append(time.perf_counter() - start)
    scene.close()
    print(f"render 3 views 96x128 (EGL):    {_pct(times)}")


def lerobot_latency(checkpoint: Path | None, chunks: int, device: str) -> None:
    from pam.executor.lerobot_policy import LeRobotPolicy

    with tempfile.TemporaryDirectory() as tmp:
        if checkpoint is None:
            from pam.executor.demos import record_demos
            from pam.executor.training import train_tiny_act

            start = time.perf_counter()
            demos = record_demos(Path(tmp) / "demos", [T2, T6], episodes_per_task=1)
            print(
                f"recorded {demos.episodes} demos, {demos.frames} frames"
                f" in {time.perf_counter() - start:.1f} s"
            )
            report = train_tiny_act(demos.root, Path(tmp) / "ckpt", demos.repo_id, steps=10)
            print(f"tiny ACT: 10 steps in {report.seconds:.1f} s, loss {report.losses[-1]:.3f}")
            checkpoint = report.checkpoint
        start = time.perf_counter()
        policy = LeRobotPolicy.load(checkpoint, device=device)
        print(f"load checkpoint: {time.perf_counter() - start:.2f} s")
        scene = build_tabletop()
        policy.task = T2
        obs = scene.loop.observe(T2)
        obs["images"] = scene.cameras.render(policy.views)
        policy.reset()
        policy.predict_chunk(obs)  # warm-up
        policy.chunk_seconds.clear()
        for _ in range(chunks):
            policy.predict_chunk(obs)
        scene.close()
    n = policy.n_action_steps
    print(
        f"{policy.policy.config.type} chunk of {n} ({device}):       {_pct(policy.chunk_seconds)}"
    )
    per_act = [s / n for s in policy.chunk_seconds]
    print(f"  amortised per 20 Hz act:      {_pct(per_act)}")


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--chunks", type=int, default=30, help="chunks to time")
    p.add_argument("--checkpoint", type=Path, help="a LeRobot pretrained_model directory")
    p.add_argument("--device", default="cpu")
    p.add_argument("--scenario", default="scenario_a")
    args = p.parse_args()
    skill_latency(args.scenario)
    render_latency()
    lerobot_latency(args.checkpoint, args.chunks, args.device)


if __name__ == "__main__":
    main()
