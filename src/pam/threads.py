"""Run a few blocking jobs side by side, one thread each (one per robot, in the demo and the
reflector), and fail as the first of them failed."""

from __future__ import annotations

import threading
from collections.abc import Callable


def run_together(
    jobs: dict[str, Callable[[], object]], on_failure: Callable[[], None] | None = None
) -> None:
    """Run every job (name -> callable) in a thread of its own and wait for all of them.

    When one raises, ``on_failure`` is called at once (to stop the others, say); once all
    have returned, the first failure is raised again here."""
    failures: list[BaseException] = []

    def one(job: Callable[[], object]) -> None:
        try:
            job()
        except BaseException as exc:  # noqa: BLE001 (raised again below, in the caller's thread)
            failures.append(exc)
            if on_failure is not None:
                on_failure()

    threads = [threading.Thread(target=one, args=(job,), name=n) for n, job in jobs.items()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if failures:
        raise failures[0]
