"""``python -m pam_predictor_service [OPTIONS]``: the same as ``pam serve predictor [OPTIONS]``."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from pam.cli.main import main as pam_main

    return pam_main(["serve", "predictor", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
