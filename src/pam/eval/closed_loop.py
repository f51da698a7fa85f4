"""Closed-loop days: the predictor's decisions carried out by the simulated arm as it lives.

Open loop, a day is generated once with nobody helping and every condition replays it; what
the predictor says changes nothing. Closed loop, each condition lives its own day: DeskSim
is stepped tick by tick, every frame (1 s) the live loop (``PredictorLoop``: the one window
builder, ``decide`` and the hard rules) decides from what perception reported so far, and a
dispatched task is carried out by the scripted arm, the way robot_sim's pick-and-place
queryable does it for the live stack. The person reacts (skips a fetch the robot did, puts
back what was not needed, waits for what the arm holds), so the day that results, its
labels included, depends on the condition: help becomes due and is satisfied by the robot.

System 1 here is ``SimArm``: one task at a time, like the executor. A dispatch the arm
cannot start (busy, the object held or already there) is refused at once; a grasp refused
when the arm gets there (the person took the object meanwhile) fails the task; a task whose
object reaches its destination succeeded. The outcomes reach the next windows through the
loop, are written to the day's robot.jsonl, and so reach the reflector.

Same routine, seed, perception and decisions: same day (DeskSim and the arm are
deterministic), so a deterministic backend gives the same closed-loop day every time.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from pathlib import Path

from pam.day import Day, DayWriter, load_day
from pam.day.format import FRAME_PATTERN
from pam.eval.datasets import DaySpec
from pam.eval.runner import DayRun
from pam.executor.status import Phase, Refusal, TaskStatus
from pam.memory.catalog import TaskCatalog
from pam.perception import RobotOutcome
from pam.predictor.gate import calls_since, model_calls
from pam.predictor.loop import PredictorLoop
from pam.predictor.prediction import TaskPredictor
from pam.predictor.window import TickInputs
from pam.sim.desk import DeskSim
from pam.sim.generate import FrameWriter, RenderConfig, write_logs
from pam.sim.perception import Perception
from pam.sim.routine import Routine


class SimArm:
    """System 1 on a DeskSim: the scripted arm, one task at a time (the loop's Dispatcher)."""

    def __init__(self, sim: DeskSim) -> None:
        self.sim = sim
        self._ids = itertools.count(1)
        self._running: str | None = None  # the task id of the arm's current job
        self._log_size = 0

    def dispatch(
        self, action: str, task_index: int = -1, request_id: str = "", reason: str = ""
    ) -> TaskStatus:
        """Start the task on the arm now; ``refused`` with the arm's reason when it cannot."""
        task_id = request_id or f"sim-{next(self._ids)}"
        now = self.sim.time
        if self._running is not None:
            return TaskStatus(
                task_id,
                action,
                Phase.REFUSED,
                task_index,
                f"{Refusal.BUSY.value}: another task is running",
                now,
            )
        reply = self.sim.perform(task_index)
        if not reply.accepted:
            return TaskStatus(task_id, action, Phase.REFUSED, task_index, reply.reason, now)
        self._running = task_id
        self._log_size = len(self.sim.actions)
        return TaskStatus(task_id, action, Phase.ACCEPTED, task_index, "", now)

    def finished(self) -> tuple[str, str, str] | None:
        """(task id, 'succeeded' | 'failed', reason) once the running job has ended, else None."""
        if self._running is None or self.sim.arm.busy:
            return None
        task_id, self._running = self._running, None
        ends = [a for a in self.sim.actions[self._log_size :] if a.actor == "robot"]
        last = ends[-1] if ends else None
        if last is not None and last.result == "done":
            return task_id, "succeeded", ""
        return task_id, "failed", last.reason if last is not None else "the arm stopped"


class _RecordedInputs(TickInputs):
    """The window buffers, also keeping every robot outcome of the day (for robot.jsonl)."""

    def __init__(self) -> None:
        super().__init__()
        self.outcomes: list[RobotOutcome] = []

    def add_outcome(self, outcome: RobotOutcome) -> None:
        self.outcomes.append(outcome)
        super().add_outcome(outcome)


@dataclass(frozen=True)
class LivedDay:
    """A closed-loop day on disk and what the predictor did in it."""

    day: Day
    run: DayRun


def live_day(
    predictor: TaskPredictor,
    routine: Routine,
    spec: DaySpec,
    *,
    perception: Perception,
    render: RenderConfig | None = None,
    frames: bool = False,
) -> LivedDay:
    """Live the day of ``spec`` with ``predictor`` deciding and the arm helping.

    Writes it, truth included, as ``spec.path`` (replacing an older copy) and returns it
    loaded with the per-frame run. ``frames``: the predictor gets the rendered feed (needs
    ``render``). A frame's prediction is what the system does then: the task the arm is
    carrying out, else the task the decision dispatched, else NO_ACT.
    """
    if frames and render is None:
        raise ValueError("a closed-loop day with frames needs a render size")
    sim = DeskSim(routine, spec.variant, spec.seed, day=spec.day, perception=perception)
    inputs = _RecordedInputs()
    arm = SimArm(sim)
    loop = PredictorLoop(routine.catalog, predictor, inputs, executor=arm)
    predictor.reset()
    before = model_calls(predictor)
    pred: list[int] = []
    raw: list[int] = []
    times: list[float] = []
    errors = 0
    start = time.perf_counter()
    writer = DayWriter(spec.folder, spec.day)
    with writer as tmp:
        frame_writer = FrameWriter(routine, tmp, render) if render is not None else None
        sim.on_frame = frame_writer
        try:
            while not sim.done:
                t, taken = sim.time, sim.frame_count
                for event in sim.step():
                    inputs.add_event(event)
                if sim.last_seen is not None:
                    inputs.set_state(sim.last_seen)
                done = arm.finished()
                if done is not None:
                    loop.task_finished(*done)
                if sim.frame_count == taken:
                    continue  # not a frame tick: the predictor decides once per frame
                if frames:
                    jpeg = tmp / FRAME_PATTERN.format(view="pair", index=frame_writer.index - 1)
                    inputs.add_frame(t, jpeg.read_bytes())
                running = loop.running_task
                loop.tick(t)
                decision = loop.last_decision
                p = decision.prediction
                # What the system does at this frame: the task the arm is carrying out (it
                # goes on whatever the predictor says now; a new task is refused as busy),
                # else the task it has just dispatched, else nothing.
                pred.append(running if running is not None else decision.task_index)
                raw.append(p.task_index)
                times.append(t)
                errors += p.error is not None
        finally:
            if frame_writer is not None:
                frame_writer.close()
        result = sim.result()
        write_logs(tmp, routine, sim, result, spec.seed, render, robot=inputs.outcomes)
    wall = time.perf_counter() - start
    day = load_day(writer.final, check_frames=render is not None)
    assert len(pred) == day.n_frames, (len(pred), day.n_frames)
    calls = calls_since(predictor, before, len(pred))  # a gate counts its own
    run = DayRun(pred, raw, times, errors, wall, calls, closed=True)
    return LivedDay(day, run)


class ClosedDays:
    """Days 1..N of one condition's chain, each lived closed loop when its turn comes."""

    def __init__(
        self,
        routine: Routine,
        specs: tuple[DaySpec, ...],
        *,
        perception: Perception,
        render: RenderConfig | None = None,
    ) -> None:
        self.routine = routine
        self.specs = specs
        self.perception = perception
        self.render = render

    @property
    def scenario(self) -> str:
        return self.routine.name

    @property
    def catalog(self) -> TaskCatalog:
        return self.routine.catalog

    def __len__(self) -> int:
        return len(self.specs)

    def play(self, d: int, predictor: TaskPredictor, *, frames: bool = False) -> tuple[Day, DayRun]:
        lived = live_day(
            predictor,
            self.routine,
            self.specs[d - 1],
            perception=self.perception,
            render=self.render,
            frames=frames,
        )
        return lived.day, lived.run


def closed_specs(root: Path, specs: tuple[DaySpec, ...]) -> tuple[DaySpec, ...]:
    """The chain's days, drawn as ``specs`` (same seeds and variants), kept under ``root``."""
    return tuple(DaySpec(Path(root), s.day, s.seed, s.variant) for s in specs)


__all__ = ["ClosedDays", "LivedDay", "SimArm", "closed_specs", "live_day"]
