"""``pam serve NAME``: run one service in the foreground until SIGTERM or SIGINT.

Each service's package registers its own options (``<package>.cli.register``; the same
module's ``main`` is its ``python -m`` entry point). A package that is not installed still
appears, and says how to install it, so ``pam`` works (and ``pam serve --help`` lists every
service) without the service packages. Add a service by listing it in ``SERVICES``.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable
from types import ModuleType

from pam.cli.errors import EXIT_SERVER, CliError

_RAW = argparse.RawDescriptionHelpFormatter


def _import(module: str, package_dir: str) -> ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise CliError(
            f"{module} is not installed ({exc}); install it with: "
            f".venv/bin/pip install -e {package_dir}",
            EXIT_SERVER,
        ) from None


def _service_package(
    name: str, package: str, package_dir: str, summary: str
) -> Callable[[argparse._SubParsersAction], None]:
    """Register a service whose options live in its own package (``<package>.cli.register``).

    When the package is not installed, ``pam serve NAME`` still appears and says how to
    install it.
    """

    def add(services: argparse._SubParsersAction) -> None:
        try:
            cli = importlib.import_module(f"{package}.cli")
        except ModuleNotFoundError as exc:
            if exc.name != package and not (exc.name or "").startswith(f"{package}."):
                raise
            p = services.add_parser(name, help=f"{summary} (not installed)")
            p.add_argument("args", nargs=argparse.REMAINDER)

            def missing(args: argparse.Namespace) -> int:
                _import(f"{package}.cli", package_dir)
                return EXIT_SERVER

            # any options (those of the missing service) lead to the install hint
            p.set_defaults(func=missing, any_arguments=True)
            return
        cli.register(services)

    return add


# The services `pam serve NAME` knows, in the order --help lists them.
SERVICES: dict[str, Callable[[argparse._SubParsersAction], None]] = {
    "memory": _service_package(
        "memory", "pam_memory_service", "services/memory", "the memory service"
    ),
    "executor": _service_package(
        "executor", "pam_executor_service", "services/executor", "the executor service"
    ),
    "robot_sim": _service_package(
        "robot_sim", "pam_robot_sim_service", "services/robot_sim", "the simulated desk"
    ),
    "camera": _service_package(
        "camera", "pam_camera_service", "services/camera", "the camera service"
    ),
    "predictor": _service_package(
        "predictor", "pam_predictor_service", "services/predictor", "System 2, the task predictor"
    ),
    "reflector": _service_package(
        "reflector", "pam_reflector_service", "services/reflector", "the end-of-day reflector"
    ),
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "serve",
        help="run a service in the foreground",
        formatter_class=_RAW,
        description="Run one PAM service in the foreground until SIGTERM or Ctrl-C.",
        epilog="example:\n  pam serve memory --db memory.db --addr 127.0.0.1:50051",
    )
    services = p.add_subparsers(dest="service", metavar="NAME", required=True, title="services")
    for add in SERVICES.values():
        add(services)
