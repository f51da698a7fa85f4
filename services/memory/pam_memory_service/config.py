"""``MemoryServiceConfig``: everything the memory service needs, validated on construction."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from pam.address import is_loopback, split_addr
from pam.memory.pg_store import is_postgres_url, server_of

DEFAULT_ADDR = "127.0.0.1:50051"
DEFAULT_MAX_MESSAGE_BYTES = 4 * 1024 * 1024


@dataclass(frozen=True)
class MemoryServiceConfig:
    """Settings of one memory service process.

    Example: ``MemoryServiceConfig(db=Path("memory.db"), addr="127.0.0.1:0")`` (port 0 lets
    the OS choose; the server reports the port it bound).
    """

    # The SQLite file (created if absent; its folder must exist, so that a typo in the
    # path fails at start instead of silently creating a fresh, empty store elsewhere), or
    # a postgresql:// URL (the database must exist; the schema is created in it).
    db: Path | str
    # Where to listen. Loopback by default: the service holds a person's routine.
    addr: str = DEFAULT_ADDR
    # When set, writes need 'authorization: Bearer <token>'; reads stay open so the
    # predictor and dashboards need no secret.
    token: str | None = None
    # TLS certificate chain and private key (PEM). Both or neither.
    tls_cert: Path | None = None
    tls_key: Path | None = None
    # Largest request or response; a memory is a few KiB, so the gRPC default is ample.
    max_message_bytes: int = DEFAULT_MAX_MESSAGE_BYTES
    # Worker threads. Each open Watch stream holds one for its whole life.
    max_workers: int = 32
    # Seconds in-flight calls get to finish on SIGTERM/SIGINT before they are cancelled.
    grace_s: float = 2.0

    def __post_init__(self) -> None:
        if not (isinstance(self.db, str) and is_postgres_url(self.db)):
            db = Path(self.db)
            object.__setattr__(self, "db", db)
            if db.is_dir():
                raise ValueError(f"db must be a file path, got the directory {str(db)!r}")
            if not db.parent.is_dir():
                raise ValueError(f"db folder does not exist: {str(db.parent)!r}")
        split_addr(self.addr)
        if self.token is not None and (not self.token or any(c.isspace() for c in self.token)):
            raise ValueError(f"token must be non-empty and without spaces, got {self.token!r}")
        if (self.tls_cert is None) != (self.tls_key is None):
            raise ValueError(
                f"tls_cert and tls_key go together, got tls_cert={self.tls_cert!r}"
                f" and tls_key={self.tls_key!r}"
            )
        for name in ("tls_cert", "tls_key"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, Path(value))
                if not Path(value).is_file():
                    raise ValueError(f"{name} file not found: {str(value)!r}")
        if not 1024 <= self.max_message_bytes <= 64 * 1024 * 1024:
            raise ValueError(
                f"max_message_bytes must be between 1024 and 67108864, got {self.max_message_bytes}"
            )
        if not 1 <= self.max_workers <= 1024:
            raise ValueError(f"max_workers must be between 1 and 1024, got {self.max_workers}")
        if not 0 <= self.grace_s <= 60:
            raise ValueError(f"grace_s must be between 0 and 60 seconds, got {self.grace_s}")

    @property
    def db_label(self) -> str:
        """The store as a log line may name it: the file, or PostgreSQL's host, port and
        database (never a password)."""
        if isinstance(self.db, Path):
            return str(self.db)
        return f"postgresql {server_of(self.db)}/{urlsplit(self.db).path.lstrip('/')}"

    @property
    def tls(self) -> bool:
        return self.tls_cert is not None

    @property
    def open_writes_warning(self) -> str | None:
        """One line to print when anyone on the network may write (not loopback, no token)."""
        if self.token is not None or is_loopback(split_addr(self.addr)[0]):
            return None
        return (
            f"warning: memory service on {self.addr} without a token: anyone who can reach it"
            " can change or delete memories; set --token or $PAM_MEMORY_TOKEN (and"
            " --tls-cert/--tls-key across hosts), or listen on 127.0.0.1"
        )
