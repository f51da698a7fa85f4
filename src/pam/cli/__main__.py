"""``python -m pam.cli``: the ``pam`` command without its console script."""

import sys

from pam.cli.main import main

sys.exit(main())
