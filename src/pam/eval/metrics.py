"""Per-frame classification metrics and first-fire delay (paper section 4.1).

Proactive task prediction is scored as per-frame classification over the tasks T1..Tn
plus NO_ACT. Per class: precision, recall, F1 and support. A class that is never
predicted has precision 0 (and one that never occurs has recall 0), as in scikit-learn's
``zero_division=0``; so a silent predictor scores 0 on every task, not "undefined".
The headline numbers are the macro averages over the tasks only; NO_ACT is reported
separately.

First-fire delay is measured per task occurrence: from the time the task became
appropriate to the first tick at which the predictor chose it, within the occurrence's
window (until the person did it themselves). A miss counts as the person's own
completion time, i.e. the whole window.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

from pam.memory.catalog import NO_ACT


@dataclass(frozen=True)
class ClassScore:
    precision: float
    recall: float
    f1: float
    support: int  # frames whose true label is this class
    predicted: int  # frames predicted as this class

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


def _score(tp: int, n_pred: int, n_true: int) -> ClassScore:
    p = tp / n_pred if n_pred else 0.0
    r = tp / n_true if n_true else 0.0
    f = 2 * p * r / (p + r) if p + r else 0.0
    return ClassScore(precision=p, recall=r, f1=f, support=n_true, predicted=n_pred)


def per_class(truth: Sequence[int], pred: Sequence[int], n_tasks: int) -> dict[int, ClassScore]:
    """Scores for each task index 0..n_tasks-1 and for NO_ACT (-1).

    ``truth`` and ``pred`` are per-frame task indices (-1 for NO_ACT), of equal length.
    A predicted index outside 0..n_tasks-1 counts as a wrong prediction of no class.
    """
    if len(truth) != len(pred):
        raise ValueError(f"truth has {len(truth)} frames but pred has {len(pred)}")
    classes = [*range(n_tasks), NO_ACT]
    out = {}
    for c in classes:
        tp = sum(1 for t, p in zip(truth, pred, strict=True) if t == c and p == c)
        out[c] = _score(tp, sum(1 for p in pred if p == c), sum(1 for t in truth if t == c))
    return out


@dataclass(frozen=True)
class FrameMetrics:
    """Macro averages over the tasks, NO_ACT separately, and every class's score."""

    precision: float
    recall: float
    f1: float
    no_act: ClassScore
    classes: dict[int, ClassScore]
    accuracy: float


def frame_metrics(truth: Sequence[int], pred: Sequence[int], n_tasks: int) -> FrameMetrics:
    scores = per_class(truth, pred, n_tasks)
    tasks = [scores[i] for i in range(n_tasks)]
    n = len(truth)
    correct = sum(1 for t, p in zip(truth, pred, strict=True) if t == p)
    return FrameMetrics(
        precision=sum(s.precision for s in tasks) / n_tasks,
        recall=sum(s.recall for s in tasks) / n_tasks,
        f1=sum(s.f1 for s in tasks) / n_tasks,
        no_act=scores[NO_ACT],
        classes=scores,
        accuracy=correct / n if n else 0.0,
    )


@dataclass(frozen=True)
class Occurrence:
    """One time a task was needed: appropriate from ``start_s`` until the person did it at ``end_s``."""

    task: int
    start_s: float
    end_s: float


@dataclass(frozen=True)
class Fire:
    """The delay for one occurrence; ``fired_at_s`` is None for a miss."""

    occurrence: Occurrence
    fired_at_s: float | None

    @property
    def delay_s(self) -> float:
        end = self.occurrence.end_s if self.fired_at_s is None else self.fired_at_s
        return end - self.occurrence.start_s

    @property
    def missed(self) -> bool:
        return self.fired_at_s is None


def first_fires(
    occurrences: Sequence[Occurrence], ticks: Sequence[tuple[float, int]]
) -> list[Fire]:
    """The first tick predicting each occurrence's task within [start_s, end_s].

    ``ticks`` are (time in seconds, predicted task index) pairs.
    """
    out = []
    for occ in occurrences:
        if occ.end_s < occ.start_s:
            raise ValueError(
                f"occurrence of task {occ.task} ends ({occ.end_s}) before it starts ({occ.start_s})"
            )
        hit = min(
            (t for t, p in ticks if p == occ.task and occ.start_s <= t <= occ.end_s), default=None
        )
        out.append(Fire(occurrence=occ, fired_at_s=hit))
    return out


def mean_delay(fires: Sequence[Fire]) -> float | None:
    """The day's average first-fire delay in seconds (None when no task occurred)."""
    return sum(f.delay_s for f in fires) / len(fires) if fires else None
