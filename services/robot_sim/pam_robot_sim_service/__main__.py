"""``python -m pam_robot_sim_service [OPTIONS]``: the same as ``pam serve robot_sim [OPTIONS]``."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from pam.cli.main import main as pam_main

    args = sys.argv[1:] if argv is None else argv
    return pam_main(["serve", "robot_sim", *args])


if __name__ == "__main__":
    sys.exit(main())
