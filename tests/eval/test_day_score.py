"""A live day's score: what the system chose, as the safety rules and the arm let it."""

from pathlib import Path

from pam.eval.day_score import score_day
from pam.predictor.step import TOO_LATE
from pam.sim.generate import generate_day
from pam.sim.routine import load_routine
from pam.v1 import common_pb2, decision_pb2


def test_a_task_too_late_for_the_arm_still_counts_as_predicted(tmp_path: Path) -> None:
    """Each tick of every window decides its task, vetoed each time: a task the arm was too
    slow to start (or busy with another) is still System 2's answer; a task the person held
    is not."""
    generate_day(load_routine("scenario_a"), 1, 0, tmp_path)
    day = tmp_path / "day_01"
    from pam.day import load_day

    truth = load_day(day, check_frames=False).truth

    def score(veto: str) -> dict:
        decisions = {}
        for o in truth.occurrences:
            for t in range(int(o.appropriate_from) + 1, int(o.appropriate_until)):
                time = common_pb2.SimTime(day=1, t_s=float(t))
                decisions[t] = decision_pb2.Decision(time=time, task_index=o.task_index, veto=veto)
        return score_day(day, decisions)

    late = score(f"{TOO_LATE}: the person usually does it by 30 s")
    assert late["recall"] > 0.8 and late["recall"] == score("task 2 is already running")["recall"]
    assert score("the person is holding or touching the cereal")["recall"] == 0.0
