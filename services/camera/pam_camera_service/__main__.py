"""``python -m pam_camera_service [OPTIONS]``: the same as ``pam serve camera [OPTIONS]``."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    from pam.cli.main import main as pam_main

    args = sys.argv[1:] if argv is None else argv
    return pam_main(["serve", "camera", *args])


if __name__ == "__main__":
    sys.exit(main())
