"""``python -m pam_executor_service [OPTIONS]``: the same as ``pam serve executor [OPTIONS]``.

One code path: the options, the config and the run loop are those of the ``pam`` CLI, so
the two ways to start the service cannot drift apart.
"""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from pam.cli.main import main as pam_main

    args = sys.argv[1:] if argv is None else argv
    return pam_main(["serve", "executor", *args])


if __name__ == "__main__":
    sys.exit(main())
