"""``python -m pam_memory_service [OPTIONS]``: the same as ``pam serve memory [OPTIONS]``.

One code path: both run this package's CLI (``pam_memory_service.cli``), so the two ways to
start the service cannot drift apart.
"""

from __future__ import annotations

import sys

from pam_memory_service.cli import main

if __name__ == "__main__":
    sys.exit(main())
