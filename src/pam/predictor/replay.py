"""A recorded day replayed tick by tick, as the predictor service would have lived it.

``DayFeed`` pushes the day's perceived inputs into a ``TickInputs`` in time order, as the
bus would have delivered them (events when reported, the tracker's scene state, the
1 fps frames when asked for), and yields each frame's time; ``replay`` runs a predictor
over every tick through the one decision step. Only the perceived part of the day is read:
a day with its ``truth/`` folder removed replays identically.
"""

from __future__ import annotations

from collections.abc import Iterator

from pam.day import Day
from pam.perception import RobotOutcome
from pam.predictor.prediction import TaskPredictor
from pam.predictor.safety import SafetyFilter
from pam.predictor.step import Decision, decide
from pam.predictor.window import TickInputs


class DayFeed:
    """Iterate the ticks of ``day`` (one per frame, t = i / fps), filling ``inputs``."""

    def __init__(self, day: Day, *, frames: bool = False, inputs: TickInputs | None = None) -> None:
        if frames and not day.rendered:
            raise ValueError(f"{day.path}: the day has no frames (generated with --no-render)")
        self.day = day
        self.frames = frames
        self.inputs = inputs or TickInputs()

    def __len__(self) -> int:
        return self.day.n_frames

    def __iter__(self) -> Iterator[float]:
        day, inputs = self.day, self.inputs
        inputs.clear()
        events, states = day.events, day.states
        k = j = 0
        for i in range(day.n_frames):
            t = i / day.fps
            while k < len(events) and events[k].t <= t + 1e-6:
                inputs.add_event(events[k])
                k += 1
            while j < len(states) and states[j].t <= t + 1e-6:
                inputs.set_state(states[j])
                j += 1
            if self.frames:
                inputs.add_frame(t, day.frame_path(i).read_bytes())
            yield t


def replay(predictor: TaskPredictor, day: Day, *, frames: bool = False) -> list[Decision]:
    """Every tick of ``day`` through ``predictor`` and the hard rules, in order.

    Open loop: nothing is carried out, so a dispatch is reported back to the next ticks as
    ``dispatched`` (what the robot would have done) and no task is ever 'running'.
    """
    safety = SafetyFilter(day.catalog)
    feed = DayFeed(day, frames=frames)
    predictor.reset()
    out = []
    for t in feed:
        decision = decide(predictor, safety, feed.inputs.window(t))
        if decision.dispatch:
            index = decision.prediction.task_index
            feed.inputs.add_outcome(RobotOutcome(t, index, day.catalog[index].action, "dispatched"))
        out.append(decision)
    return out
