"""Real-time factor of the physical FR3 beside a DeskSim day (pam.sim.live_arm), in-process.

Plays Scenario A's day 1 with the arm idle up to T1's window, then carries T1 (the cereal
from the shelf to the person) with the embedded skill, and prints simulated seconds per wall
second for each part: the idle arm (physics skipped while nothing moves) and the arm
carrying (MuJoCo + the OSC at 500 Hz). The day is played ``--repeat`` times (the machine's
speed varies from run to run); the median is judged. Target: >= 10x with the arm moving.

    python bench/live_arm.py [--seed S] [--day N] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from pam.sim.desk import DeskSim
from pam.sim.live_arm import LiveArm
from pam.sim.routine import load_routine


def carry(routine, seed: int, day: int, start: float) -> tuple[float, float]:
    """One day up to the cereal's delivery: (idle, carrying) simulated s per wall s."""
    sim = DeskSim(routine, seed=seed, day=day)
    sim.step()
    wall = time.perf_counter()
    arm = LiveArm(sim)
    print(f"desk built and settled in {time.perf_counter() - wall:.3f} s")

    wall, cpu, t0 = time.perf_counter(), time.process_time(), sim.time
    while sim.time < start:
        sim.step()  # the person, then the arm (DeskSim's arm slot)
    idle = (sim.time - t0) / (time.perf_counter() - wall)
    idle_cpu = (sim.time - t0) / (time.process_time() - cpu)
    skipped = arm.stats.periods_skipped
    print(
        f"idle:     {idle:8.1f}x real time, {idle_cpu:6.1f}x per CPU second "
        f"({skipped} of {skipped + arm.stats.periods_run} periods skipped)"
    )

    skill = arm.skill("cereal", "next to the person")

    def drive() -> None:
        if skill.outcome is None:
            arm.act(skill)

    run0 = arm.stats.periods_run
    arm.after_period = drive
    wall, cpu, t0 = time.perf_counter(), time.process_time(), sim.time
    done: list = []
    while not done and skill.outcome is None and sim.time < start + 60:
        sim.step()
        done = [a for a in sim.actions if a.actor == "robot"]
    moving = (sim.time - t0) / (time.perf_counter() - wall)
    moving_cpu = (sim.time - t0) / (time.process_time() - cpu)
    print(
        f"carrying: {moving:8.1f}x real time, {moving_cpu:6.1f}x per CPU second "
        f"({sim.time - t0:.1f} s simulated, {arm.stats.periods_run - run0} periods of physics)"
    )
    what = f"{done[0].result} to {done[0].destination}" if done else f"not done ({skill.outcome})"
    print(f"the cereal: {what}; load average {os.getloadavg()[0]:.1f}")
    return idle, moving


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--day", type=int, default=1)
    ap.add_argument("--start", type=float, default=9.5, help="s: when to dispatch T1")
    ap.add_argument("--repeat", type=int, default=3, help="days played; the median is judged")
    args = ap.parse_args()
    routine = load_routine("scenario_a")
    runs = [carry(routine, args.seed, args.day, args.start) for _ in range(max(1, args.repeat))]
    moving = statistics.median(m for _, m in runs)
    idle = statistics.median(i for i, _ in runs)
    print(f"median of {len(runs)}: idle {idle:.1f}x, carrying {moving:.1f}x real time")
    print(f"target >= 10x while carrying: {'met' if moving >= 10 else 'NOT met'}")


if __name__ == "__main__":
    main()
