"""What every service's command line shares: the config -> run -> error mapping, and the
``python -m pam_<name>_service`` entry point.

A service's ``cli.py`` has ``register(services)`` (adds ``pam serve NAME`` and its options)
and ``main(argv)``; both ``pam serve NAME`` and ``python -m pam_<name>_service`` end in the
same ``func``, so the two ways to start a service take the same options, print the same
errors and exit with the same statuses.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from pam.cli.errors import EXIT_SERVER, EXIT_USAGE, CliError, report_error
from pam.datafile import DataFileError
from pam.opengl import choose_platform

Errors = tuple[type[BaseException], ...]


def serving[C](
    name: str,
    config_from_args: Callable[[argparse.Namespace], C],
    run: Callable[[C], int],
    *,
    usage_errors: Errors = (),
    server_errors: Errors = (OSError, RuntimeError),
) -> Callable[[argparse.Namespace], int]:
    """The ``func`` of ``pam serve NAME``: build the config from the flags (a ValueError is
    a usage error), then run the service.

    A failure of the run is a ``CliError`` ``serve NAME: <message>``: exit 2 for
    ``usage_errors`` (bad input: an unknown routine, an unreadable file), checked first,
    exit 1 for ``server_errors``.
    """

    def serve(args: argparse.Namespace) -> int:
        try:
            config = config_from_args(args)
        except ValueError as exc:
            raise CliError(f"serve {name}: {exc}", EXIT_USAGE) from None
        try:
            return run(config)
        except usage_errors as exc:
            raise CliError(f"serve {name}: {exc}", EXIT_USAGE) from None
        except server_errors as exc:
            raise CliError(f"serve {name}: {exc}", EXIT_SERVER) from None

    return serve


def service_main(
    name: str,
    register: Callable[[argparse._SubParsersAction], None],
    argv: list[str] | None = None,
) -> int:
    """``python -m pam_<name>_service ARGS``: parse with the parser ``register`` adds (its
    usage reads ``pam serve NAME``), run it and report errors as ``pam`` does."""
    choose_platform()  # before anything imports MuJoCo (robot_sim and camera render)
    services = argparse.ArgumentParser(prog="pam serve").add_subparsers()
    register(services)
    args = services.choices[name].parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        return report_error(str(exc), exc.status)
    except DataFileError as exc:  # a loader's error the service did not catch: still bad input
        return report_error(str(exc), EXIT_USAGE)
    except KeyboardInterrupt:
        return 130
