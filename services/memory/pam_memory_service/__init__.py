"""The PAM memory service: a thin gRPC shell around ``pam.memory.SqliteMemoryStore``.

Run it with ``pam serve memory --db PATH --addr HOST:PORT`` (or ``python -m
pam_memory_service``, which takes the same options). Importing this package is cheap;
the gRPC server is built in ``pam_memory_service.server``.
"""

from pam_memory_service.config import MemoryServiceConfig

__all__ = ["MemoryServiceConfig"]
