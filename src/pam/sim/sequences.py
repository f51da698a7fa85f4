"""Seeded sequences of tasks at one desk: the arm carries out the catalogue's tasks one
after another, in a random order, starting each from wherever the last one left it.

Single trials start from the home pose; a live day does not. A sequence plays a day of the
routine (:class:`pam.sim.desk.DeskSim`) to the first moment after every task's window has
opened at which the person holds or touches none of the tasks' objects, builds the desk
with the FR3 there once (objects jittered by the seed), and dispatches every task of the
catalogue in a seeded random order to one :class:`pam.executor.executor.Executor`. Each
task ends as 'success' (the executor's success and the object resting in its destination
area, nothing else knocked), 'satisfied' (refused: the object is already there), or
'failure' with the reasons; any reflex fault of the controller and any contact with the
mannequin is reported (a fault is cleared before the next task, as an operator would).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.status import Phase, Refusal
from pam.executor.world import DESTINATION_PLACE
from pam.memory.catalog import Task
from pam.sim.arm_scene import ArmDesk
from pam.sim.desk import DeskSim
from pam.sim.routine import Routine
from pam.sim.trials import (
    SETTLE_STEPS,
    MonitoredLoop,
    PolicyChoice,
    TrialConfig,
    TrialResult,
    judge_end_state,
    settled_desk,
    skill_policy,
)
from pam.sim.world import World


@dataclass
class StepResult:
    """One task of a sequence."""

    task: str
    outcome: str  # 'success', 'satisfied' or 'failure'
    reasons: list[str] = field(default_factory=list)
    duration: float = 0.0  # s of simulated time from dispatch to the end


@dataclass
class SequenceResult:
    """A sequence: its seed, the day and moment it started from, its tasks in order."""

    seed: int
    day: int
    start_time: float
    order: list[str]
    steps: list[StepResult] = field(default_factory=list)
    faults: list[str] = field(default_factory=list)  # reflex faults, as the controller named them
    person_contacts: list[str] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def ok(self) -> bool:
        """No failed task, no reflex fault, no contact with the person."""
        return (
            not self.faults
            and not self.person_contacts
            and all(s.outcome != "failure" for s in self.steps)
        )


def sequence_state(routine: Routine, seed: int, day: int) -> tuple[World, float] | None:
    """The world and time (s) of the first tick, once every task's window has opened, at
    which the person holds or touches none of the tasks' objects (None: never that day)."""
    occ = DeskSim(routine, seed=seed, day=day, record_states=False).run().occurrences
    if not occ:
        return None
    opened = max(o.appropriate_from for o in occ)
    names = {routine.task_object(t) for t in routine.catalog}
    sim = DeskSim(routine, seed=seed, day=day, record_states=False)
    while not sim.done:
        w = sim.world
        if sim.time >= opened and not any(w.is_touched(n) for n in names):
            return w, sim.time
        sim.step()
    return None


def run_sequence(
    routine: Routine,
    seed: int,
    order: list[str] | None = None,
    config: TrialConfig | None = None,
    policy: PolicyChoice = skill_policy,
) -> SequenceResult:
    """Run the catalogue's tasks in ``order`` (default: a permutation drawn from ``seed``)."""
    wall = time.perf_counter()
    config = config or TrialConfig()
    catalog = routine.catalog
    rng = np.random.default_rng(seed)
    ids = [t.id for t in catalog]
    order = list(order) if order is not None else [ids[i] for i in rng.permutation(len(ids))]
    day = 1 + seed % (len(routine.days) or 1)
    found = sequence_state(routine, seed, day)
    if found is None:
        result = SequenceResult(seed, day, 0.0, order)
        result.steps = [
            StepResult(t, "failure", ["setup: no moment frees every object"]) for t in order
        ]
        return result
    world, t_day = found
    result = SequenceResult(seed, day, round(t_day, 2), order)
    desk, arm_world, loop = settled_desk(world, rng, config)
    controller = loop.controller
    tasks = {t.id: t for t in catalog}
    executor = Executor(
        catalog,
        arm_world,
        loop,
        policy(tasks[order[0]], desk),
        ExecutorConfig(max_task_time=config.max_task_time),
    )
    try:
        for task_id in order:
            result.steps.append(_step(executor, loop, desk, routine, tasks[task_id], config))
            if controller.fault:
                result.faults.append(f"{task_id}: {controller.fault}")
                controller.reset_fault()
    finally:
        executor.close()
    result.person_contacts = [f"{a} / {b}" for a, b in sorted(loop.person_contacts)]
    result.wall_s = round(time.perf_counter() - wall, 2)
    return result


def _step(
    executor: Executor,
    loop: MonitoredLoop,
    desk: ArmDesk,
    routine: Routine,
    task: Task,
    config: TrialConfig,
) -> StepResult:
    """Dispatch one task, wait for it, let the scene settle and judge the end state."""
    name = routine.task_object(task)
    start = {n: desk.body_position(n) for n in desk.present}
    status = executor.dispatch(task.action, reason="sequence")
    if status.phase is Phase.REFUSED:
        if status.refusal is Refusal.SATISFIED:
            return StepResult(task.id, "satisfied", [status.reason])
        return StepResult(task.id, "failure", [status.reason])
    final = executor.wait(status.task_id, timeout=600.0)
    step = StepResult(task.id, "failure", duration=round(final.time - status.time, 2))
    if final.phase is not Phase.SUCCEEDED:
        step.reasons.append(final.reason or final.phase.value)
    loop.physics(SETTLE_STEPS)
    scratch = TrialResult(task.id, 0, 0, 0, 0.0, "")
    goal = DESTINATION_PLACE[task.location]
    step.reasons += judge_end_state(desk, name, goal, start, scratch, config.moved_tolerance)
    step.outcome = "success" if not step.reasons else "failure"
    return step
