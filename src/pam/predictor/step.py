"""One decision step: window -> backend -> hard safety rules -> decision.

The live loop (``pam.predictor.loop``), the evaluation, ``pam predict`` and the benchmarks
all decide through ``decide``, so a number measured offline is the number the service
would have produced on the same inputs.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, replace

from pam.memory.catalog import NO_ACT
from pam.perception import Observation
from pam.predictor.prediction import Prediction, TaskPredictor
from pam.predictor.safety import SafetyFilter, SceneFacts

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Decision:
    """What one tick decided, before anything is sent to System 1."""

    t: float
    prediction: Prediction
    dispatch: bool  # a task may go to System 1 (False for NO_ACT and when all were vetoed)
    veto: str | None  # why a hard rule blocked the predicted task
    fsm_state: str | None  # the phase a memory backend believes the person is in
    chosen: int = (
        NO_ACT  # the task that may go: the predicted one, or the first allowed alternative
    )

    @property
    def task_index(self) -> int:
        """The task System 1 gets, or NO_ACT when none may go."""
        return self.chosen if self.dispatch else NO_ACT


# The veto of a task not started because the person usually does it before the robot
# could get there (``decide``'s ``start_lead_s``): System 2 asked in time, and the
# reflector service counts it as asked.
TOO_LATE = "too late to start"


def decide(
    predictor: TaskPredictor,
    safety: SafetyFilter,
    window: Observation,
    *,
    running_task: int | None = None,
    start_lead_s: float = 0.0,
) -> Decision:
    """The decision for ``window``: the backend's prediction under the hard safety rules.

    ``running_task`` is the catalogue index of the task System 1 is carrying out (it is
    not dispatched again). The facts the rules check come from the window's perceived
    scene state only. When they veto the predicted task, the first of the prediction's
    ``alternatives`` that they allow is chosen instead. A backend that raises, or answers
    something other than a Prediction, breaks its contract: the tick is NO_ACT with an
    ``internal`` error, logged, and the next tick asks the backend again.

    ``start_lead_s`` (the live stack's: the seconds its robot needs to get hold of an
    object): a predicted task that the backend says the person usually does before then
    (``Prediction.start_by``) is vetoed as ``TOO_LATE``, and an alternative may go instead.
    """
    prediction = _predict(predictor, window)
    facts = SceneFacts.of(window.state, running_task)
    checked = safety.check(prediction, facts)
    chosen = prediction.task_index
    start_by = prediction.start_by
    late = start_by is not None and start_lead_s > 0 and window.t + start_lead_s > start_by
    if checked.dispatch and late:
        checked = replace(
            checked,
            dispatch=False,
            veto=f"{TOO_LATE}: the person usually does it by {start_by:.0f} s, and the "
            f"robot needs {start_lead_s:.0f} s to get there",
        )
    if not checked.dispatch and checked.veto is not None:
        # The best task is vetoed: the next one the backend found due may go instead.
        chosen = next(
            (k for k in prediction.alternatives if k != chosen and safety.veto(k, facts) is None),
            NO_ACT,
        )
    return Decision(
        t=window.t,
        prediction=prediction,
        dispatch=checked.dispatch or chosen != NO_ACT,
        veto=checked.veto,
        fsm_state=getattr(predictor, "state", None),
        chosen=chosen if (checked.dispatch or chosen != NO_ACT) else NO_ACT,
    )


def _predict(predictor: TaskPredictor, window: Observation) -> Prediction:
    """The backend's prediction for ``window``; never raises, whatever the backend does."""
    try:
        prediction = predictor.predict(window)
    except Exception as exc:
        log.error(
            "predictor %s raised at t=%.1f; NO_ACT for this tick",
            type(predictor).__name__,
            window.t,
            exc_info=True,
        )
        return Prediction.no_act(f"internal: {type(exc).__name__}: {exc}")
    if not isinstance(prediction, Prediction):
        log.error(
            "predictor %s answered a %s at t=%.1f; NO_ACT for this tick",
            type(predictor).__name__,
            type(prediction).__name__,
            window.t,
        )
        return Prediction.no_act(
            f"internal: the backend answered a {type(prediction).__name__}, not a Prediction"
        )
    return prediction
