"""The PAM executor service: a thin gRPC shell around ``pam.executor.Executor``.

Run it with ``pam serve executor --addr HOST:PORT`` (or ``python -m pam_executor_service``,
which takes the same options). Importing this package is cheap; the server (and MuJoCo)
are loaded in ``pam_executor_service.server``.
"""

from pam_executor_service.config import ExecutorServiceConfig

__all__ = ["ExecutorServiceConfig"]
