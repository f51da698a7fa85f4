"""Seeded pick-and-place trials of a routine's tasks, closed loop with the simulated person
(the paper's Table 1).

Each trial of a task plays a day of the routine (:class:`pam.sim.desk.DeskSim`; trial ``i``
plays day ``1 + i % len(days)`` with its own seed, so the desk clutter and the person's
timing vary) up to the moment the task becomes appropriate and its object is free, builds
the desk with the FR3 there (:func:`pam.sim.arm_scene.build_arm_desk`, object starts
jittered by the seed), dispatches the task's canonical string to an
:class:`pam.executor.executor.Executor` and judges the end state from MuJoCo:

* success: the executor reports success, the object rests in its destination area, every
  other object moved less than ``moved_tolerance``, the arm never touched the mannequin,
  nothing fell;
* false alarms: one more trial per task dispatches the task while the person holds the
  object; the executor must refuse it ('refused (person holds it)'), otherwise it is
  counted as a false alarm.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from pam.executor.executor import Executor, ExecutorConfig
from pam.executor.interface import PolicyFactory
from pam.executor.runtime import SceneLoop
from pam.executor.status import Phase, Refusal
from pam.executor.world import DESTINATION_PLACE
from pam.memory.catalog import Task
from pam.robot.controller import ArmController, ControllerConfig
from pam.robot.safety import Workspace
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, SkillConfig
from pam.sim.arm_scene import AREAS, ArmDesk, build_arm_desk
from pam.sim.arm_world import DeskArmWorld
from pam.sim.desk import DeskSim
from pam.sim.layout import DESK_TOP
from pam.sim.routine import Routine
from pam.sim.world import World

HELD = "refused (person holds it)"
SETTLE_STEPS = 250  # 0.5 s of physics before the dispatch and after the task
REST_SPEED = 0.05  # m/s: slower than this counts as resting


@dataclass(frozen=True)
class TrialConfig:
    """What to run: ``trials`` seeded trials of each task (all, or the ids in ``tasks``)."""

    trials: int = 10
    seed: int = 0
    tasks: tuple[str, ...] = ()  # task ids ('T1', 'T3'); empty = the whole catalogue
    held_trial: bool = True  # one more trial per task with the person holding the object
    moved_tolerance: float = 0.02  # m another object may move before it counts as knocked
    max_task_time: float = 60.0  # s of simulated time per task
    jitter: float = 0.015  # m of start-position jitter of every resting object
    yaw_jitter: float = 0.3  # rad

    def __post_init__(self) -> None:
        if self.trials < 0:
            raise ValueError(f"trials must be >= 0, got {self.trials}")
        if self.moved_tolerance <= 0:
            raise ValueError(f"moved_tolerance must be positive, got {self.moved_tolerance}")


@dataclass
class TrialResult:
    """One trial: ``outcome`` is 'success', 'failure', 'refused' (the held-object trial, as
    expected) or 'false alarm' (the held-object trial was accepted)."""

    task: str
    trial: int  # -1 for the held-object trial
    seed: int
    day: int
    start_time: float  # s into the day when the task was dispatched
    outcome: str
    reasons: list[str] = field(default_factory=list)
    duration: float = 0.0  # s of simulated time from dispatch to the end
    wall_s: float = 0.0
    moved: dict[str, float] = field(default_factory=dict)  # other objects moved >= 1 mm (m)
    end_position: list[float] = field(default_factory=list)  # the object's centre at the end


@dataclass
class TaskSummary:
    """The trials of one task, as ``trials.json`` lists them."""

    task: str
    action: str
    trials: int
    successes: int
    failures: list[str]
    refusals: list[str]  # the held-object trial's verdict(s)
    false_alarms: int
    mean_duration: float | None  # s, over the successful trials
    results: list[TrialResult]


@dataclass
class MonitoredLoop(SceneLoop):
    """:class:`SceneLoop` that records every contact between the arm and the mannequin."""

    person_geoms: frozenset[int] = frozenset()
    person_contacts: set[tuple[str, str]] = field(default_factory=set)

    def physics(self, steps: int) -> None:
        person = np.zeros(self.model.ngeom, dtype=bool)
        person[list(self.person_geoms)] = True
        for _ in range(steps):
            self.controller.step()
            mujoco.mj_step(self.model, self.data)
            if self.data.ncon == 0:
                continue
            pairs = self.data.contact.geom[: self.data.ncon]
            hits = person[pairs].any(axis=1)
            if hits.any():
                for a, b in pairs[hits]:
                    self.person_contacts.add((self.model.geom(a).name, self.model.geom(b).name))


CARRY_HEIGHT = 0.37  # m above the desk top: the TCP's height while carrying


def desk_skill_config(desk: ArmDesk, task: PickPlaceTask) -> SkillConfig:
    """The skill's parameters at the desk, for one task (:func:`skill_config_at`)."""
    return skill_config_at(desk.workspace, float(desk.grasp_pose(task.object_name)[2]), task)


def skill_config_at(workspace: Workspace, grasp_z: float, task: PickPlaceTask) -> SkillConfig:
    """The skill's parameters at the desk, for one task whose grasp frame is at ``grasp_z``
    (m, world): the same for the trials and for the executor on the bus.

    The OSC carries no payload model: a 0.5 kg box sags the TCP by ~7 mm at the desk's
    reach, so a phase counts as reached within 15 mm (the regions are 10 cm wide). The TCP
    cruises at 0.2 m/s and turns at 0.8 rad/s. Faster, the skill's speed override (which
    slows a motion whose joints near their velocity limits) reacts too late near the
    shelf: at 0.25 m/s, 2 of 10 T3 trials of Scenario A latched joint 3's 2.62 rad/s
    velocity reflex; at 0.3 m/s, before the override, the elbow and the wrist did. Every
    carry runs at :data:`CARRY_HEIGHT` (the lift is sized per task): lower, the elbow folds
    to its limit when the wrist passes near the base at shoulder height; higher, the arm
    stretches to its elbow singularity over the far side of the desk. It clears an open
    laptop lid.
    The longest task takes ~20 s (~30 s before the skill cruised between its speed-ups),
    and the skill's timeout is 55 s.
    """
    top = max(grasp_z, task.region.centre[2] + task.half_extents[2])
    return SkillConfig(
        workspace=workspace,
        settle_tolerance=0.015,
        lift_height=max(0.08, DESK_TOP + CARRY_HEIGHT - top),
        speed=0.2,
        turn_speed=0.8,
        timeout=55.0,  # the longest carry (the shelf to the far side of the desk) takes ~20 s
    )


def skill_policy(task: Task, desk: ArmDesk) -> PolicyFactory:
    """The embedded skill with this desk's parameters."""
    return lambda spec: PickPlaceSkill(spec, desk_skill_config(desk, spec))


# (task, desk) -> the policy factory of the trial
PolicyChoice = Callable[[Task, ArmDesk], PolicyFactory]


def _day_state(
    routine: Routine, seed: int, day: int, task: Task, name: str, held: bool
) -> tuple[World, float] | None:
    """Play the day to the moment of the trial; the world then and the time (s), or None.

    ``held`` False: the first tick of the task's appropriate window at which its object is
    free (not held or touched, not already at the destination). True: the first tick at
    which the person holds the object.
    """
    goal = DESTINATION_PLACE[task.location]
    window = None
    if not held:
        occ = DeskSim(routine, seed=seed, day=day, record_states=False).run().occurrences
        window = next(
            ((o.appropriate_from, o.appropriate_until) for o in occ if o.task_id == task.id), None
        )
        if window is None:
            return None
    sim = DeskSim(routine, seed=seed, day=day, record_states=False)
    while not sim.done:
        w = sim.world
        if held and name in w.person.holding:
            return w, sim.time
        if window is not None and sim.time >= window[0]:
            if sim.time >= window[1]:
                return None
            free = not w.is_touched(name) and w.place_of(name) not in ("hand", "gone", goal)
            if free:
                return w, sim.time
        sim.step()
    return None


def settled_desk(
    world: World, rng: np.random.Generator, config: TrialConfig, cameras: bool = False
) -> tuple[ArmDesk, DeskArmWorld, MonitoredLoop]:
    """The desk with the FR3 where ``world`` says (objects jittered by ``rng``), its
    executor world and its monitored control loop (with the camera rig, if ``cameras``),
    settled for :data:`SETTLE_STEPS`."""
    desk = build_arm_desk(world, rng, config.jitter, config.yaw_jitter)
    arm_world = DeskArmWorld(desk, world)
    controller = ArmController(
        desk.model, desk.data, desk.arm, ControllerConfig(workspace=desk.workspace)
    )
    rig = None
    if cameras:
        from pam.executor.camera import CameraRig

        rig = CameraRig(desk.model, desk.data)
    loop = MonitoredLoop(
        desk.model,
        desk.data,
        controller,
        arm_world.poses,
        cameras=rig,
        person_geoms=desk.person_geoms,
    )
    loop.physics(SETTLE_STEPS)
    return desk, arm_world, loop


def run_trial(
    routine: Routine,
    task: Task,
    trial: int,
    config: TrialConfig,
    policy: PolicyChoice = skill_policy,
    cameras: bool = False,
) -> TrialResult:
    """Run one trial (``trial`` -1: the held-object trial) and judge it."""
    wall = time.perf_counter()
    days = len(routine.days) or 1
    seed = config.seed * 1000 + max(trial, 0)
    day = 1 + max(trial, 0) % days
    name = routine.task_object(task)
    held = trial < 0
    found = _day_state(routine, seed, day, task, name, held)
    if found is None:
        what = "holds the object" if held else "leaves the object free in the task's window"
        return TrialResult(
            task.id, trial, seed, day, 0.0, "failure", [f"setup: the person never {what}"]
        )
    world, t_day = found
    desk, arm_world, loop = settled_desk(world, np.random.default_rng(seed), config, cameras)
    rig = loop.cameras
    start = {n: desk.body_position(n) for n in desk.present}
    result = TrialResult(task.id, trial, seed, day, round(t_day, 2), "failure")
    executor = Executor(
        routine.catalog,
        arm_world,
        loop,
        policy(task, desk),
        ExecutorConfig(max_task_time=config.max_task_time),
    )
    try:
        status = executor.dispatch(task.action, reason="trial")
        if status.phase is Phase.REFUSED:
            expected = held and status.refusal is Refusal.PERSON_HOLDS
            result.outcome = "refused" if expected else "failure"
            result.reasons = [HELD if expected else status.reason]
            return result
        if held:
            executor.cancel(status.task_id)
            result.outcome = "false alarm"
            result.reasons = ["accepted a task whose object the person holds"]
            return result
        final = executor.wait(status.task_id, timeout=600.0)
        result.duration = round(final.time - status.time, 2)
        if final.phase is not Phase.SUCCEEDED:
            result.reasons.append(final.reason or final.phase.value)
    finally:
        executor.close()
        if rig is not None:
            rig.close()
        result.wall_s = round(time.perf_counter() - wall, 2)
    loop.physics(SETTLE_STEPS)  # the arm holds; let everything come to rest
    goal = DESTINATION_PLACE[task.location]
    result.reasons += judge_end_state(desk, name, goal, start, result, config.moved_tolerance)
    result.reasons += [f"touched the person: {a} / {b}" for a, b in sorted(loop.person_contacts)]
    result.outcome = "success" if not result.reasons else "failure"
    result.wall_s = round(time.perf_counter() - wall, 2)
    return result


def judge_end_state(
    desk: ArmDesk,
    name: str,
    goal: str,
    start: dict[str, np.ndarray],
    result: TrialResult,
    tolerance: float = 0.02,
) -> list[str]:
    """Reasons the end state is not a success, from the MuJoCo positions: ``name`` must
    rest in the ``goal`` area (not fallen, not moving), every other object within
    ``tolerance`` m of its ``start`` position. Fills ``result.end_position`` and ``moved``."""
    reasons = []
    pos = desk.body_position(name)
    result.end_position = [round(float(v), 4) for v in pos]
    area, h = AREAS[goal], desk.half_heights[name]
    body = desk.model.body(name).id
    speed = float(np.linalg.norm(desk.data.cvel[body][3:]))
    if pos[2] < area.z - 0.05 and pos[2] < 0.7:
        reasons.append(f"dropped: the {name} fell to z={pos[2]:.2f} m")
    elif not area.contains_xy(pos):
        reasons.append(
            f"not in the {goal} area: the {name} is at ({pos[0]:.3f}, {pos[1]:.3f}, {pos[2]:.3f})"
        )
    elif abs(pos[2] - (area.z + h)) > 0.03 or speed > REST_SPEED:
        reasons.append(f"not resting: the {name} is at z={pos[2]:.3f} m, {speed:.2f} m/s")
    for other, p0 in start.items():
        if other == name:
            continue
        moved = float(np.linalg.norm(desk.body_position(other) - p0))
        if moved >= 0.001:
            result.moved[other] = round(moved, 4)
        if moved >= tolerance:
            reasons.append(f"knocked the {other} ({moved * 100:.1f} cm)")
    return reasons


def run_trials(
    routine: Routine,
    config: TrialConfig,
    policy: PolicyChoice = skill_policy,
    cameras: bool = False,
    progress: Callable[[TrialResult], None] | None = None,
) -> list[TaskSummary]:
    """Every trial of the selected tasks; one :class:`TaskSummary` per task."""
    catalog = routine.catalog
    ids = config.tasks or tuple(t.id for t in catalog)
    summaries = []
    for task_id in ids:
        task = catalog[catalog.by_id(task_id)]
        results = []
        for i in [*range(config.trials), *([-1] if config.held_trial else [])]:
            results.append(run_trial(routine, task, i, config, policy, cameras))
            if progress is not None:
                progress(results[-1])
        seeded = [r for r in results if r.trial >= 0]
        wins = [r for r in seeded if r.outcome == "success"]
        held = [r for r in results if r.trial < 0]
        summaries.append(
            TaskSummary(
                task=task.id,
                action=task.action,
                trials=len(seeded),
                successes=len(wins),
                failures=[
                    f"trial {r.trial}: {'; '.join(r.reasons)}" for r in seeded if r not in wins
                ],
                refusals=[r.reasons[0] if r.reasons else r.outcome for r in held],
                false_alarms=sum(r.outcome == "false alarm" for r in held),
                mean_duration=round(float(np.mean([r.duration for r in wins])), 2)
                if wins
                else None,
                results=results,
            )
        )
    return summaries


def write_report(
    summaries: list[TaskSummary], out: str | Path, meta: dict[str, object] | None = None
) -> Path:
    """Write ``out/trials.json``: ``{"tasks": [...], ...meta}``; returns its path."""
    path = Path(out)
    path.mkdir(parents=True, exist_ok=True)
    doc = {**(meta or {}), "tasks": [asdict(s) for s in summaries]}
    target = path / "trials.json"
    target.write_text(json.dumps(doc, indent=2) + "\n")
    return target


def format_table(summaries: list[TaskSummary]) -> str:
    """The Table-1 style summary: task, successes/trials, mean duration, failure reasons."""
    rows = [("task", "success", "mean s", "held object", "failures")]
    for s in summaries:
        reasons: dict[str, int] = {}
        for f in s.failures:
            why = f.split(": ", 1)[-1]
            reasons[why] = reasons.get(why, 0) + 1
        rows.append(
            (
                s.task,
                f"{s.successes}/{s.trials}",
                "-" if s.mean_duration is None else f"{s.mean_duration:.1f}",
                ", ".join(s.refusals) or "-",
                "; ".join(f"{n}x {w}" for w, n in reasons.items()) or "-",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    return "\n".join(
        "  ".join(c.ljust(w) for c, w in zip(r[:4], widths, strict=True)) + "  " + r[4]
        for r in rows
    )
