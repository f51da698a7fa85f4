"""Day folders (``pam.day/v2``, docs/day-format.md): one format for every day the system sees.

The simulator writes them (``pam sim generate``), robot_sim writes its ground truth, the
camera records them, an importer makes them from real recordings; the evaluation, ``pam
predict`` and ``pam reflect`` read them. ``load_day`` gives the perceived part (all that
System 2 may see); ``Day.truth`` the labels and the action log (the scorer's).
"""

from pam.day.format import DAY_FORMAT, FRAME_PATTERN, VIEWS
from pam.day.reader import Day, DayFormatError, DayTruth, load_day, load_truth
from pam.day.truth import ActionRecord, FrameLabel, TaskOccurrence
from pam.day.writer import (
    DayWriter,
    jsonl,
    labels_csv,
    perceived_meta,
    write_perceived,
    write_truth,
)

__all__ = [
    "DAY_FORMAT",
    "FRAME_PATTERN",
    "VIEWS",
    "ActionRecord",
    "Day",
    "DayFormatError",
    "DayTruth",
    "DayWriter",
    "FrameLabel",
    "TaskOccurrence",
    "jsonl",
    "labels_csv",
    "load_day",
    "load_truth",
    "perceived_meta",
    "write_perceived",
    "write_truth",
]
