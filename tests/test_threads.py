"""pam.threads.run_together: all jobs run at once; the first failure stops the rest and is raised."""

import threading

import pytest

from pam.threads import run_together


def test_jobs_run_side_by_side_and_a_failure_stops_the_others():
    both = threading.Barrier(2, timeout=5)  # each job waits for the other: only together
    run_together({"a": both.wait, "b": both.wait})

    stop = threading.Event()

    def fails():
        raise ValueError("robot 2 broke")

    with pytest.raises(ValueError, match="robot 2 broke"):
        run_together({"waits": lambda: stop.wait(10), "fails": fails}, on_failure=stop.set)
    assert stop.is_set()
