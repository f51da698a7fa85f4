"""The reflector service's configuration, validated where it is built."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pam.bus.session import ZenohConfig


@dataclass(frozen=True)
class ReflectorServiceConfig:
    memory_addr: str  # memory service HOST:PORT (where new versions are written)
    memory_tls_ca: Path | None = None  # speak TLS to the memory service, trusting this CA (PEM)
    routine: str = "scenario_a"  # whose task catalogue rules must use
    robot: str = "desk"
    memory_user: str = "demo"
    memory_name: str = "fsm"
    kind: str = "fsm"  # the memory kind to build when none exists yet
    backend: str = "embedded"
    vlm_url: str = "http://127.0.0.1:8000/v1"
    vlm_model: str = "Qwen/Qwen3.5-27B-FP8"
    vlm_api_key: str = ""
    memory_token: str | None = None  # bearer token when the memory service guards writes
    max_days: int | None = None  # stop after reflecting this many days (tests, demo)
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)
    # Which finished days to reflect on: 'camera' (the camera's recordings, announced on
    # pam/<robot>/camera/day_recorded: frames, events, scene states) or 'robot_sim' (its
    # day folders, announced with DayEnd: no frames). Either way only the perceived part
    # of the folder is read, never its truth/.
    days_from: str = "camera"
    # With days_from 'camera': how long to wait for the other end-of-day message (day/end or
    # the camera's recording) once one came, before reflecting with what there is.
    join_wait_s: float = 30.0
    # A recording that is not on this host: how long to ask the camera for it over the bus.
    fetch_timeout_s: float = 60.0

    def __post_init__(self) -> None:
        if self.memory_tls_ca is not None and not Path(self.memory_tls_ca).is_file():
            raise ValueError(f"memory_tls_ca file not found: {str(self.memory_tls_ca)!r}")
        if ":" not in self.memory_addr or not self.memory_addr.rsplit(":", 1)[1].isdigit():
            raise ValueError(f"memory_addr must be HOST:PORT, got {self.memory_addr!r}")
        if self.kind not in ("fsm", "list"):
            raise ValueError(f"kind must be 'fsm' or 'list', got {self.kind!r}")
        if self.backend not in ("embedded", "vlm"):
            raise ValueError(f"backend must be 'embedded' or 'vlm', got {self.backend!r}")
        if self.backend == "vlm":  # the server's settings, checked before anything starts
            from pam.vlm.chat import VlmConfig

            VlmConfig.for_reflector(
                base_url=self.vlm_url, model=self.vlm_model, api_key=self.vlm_api_key
            )
        if self.days_from not in ("camera", "robot_sim"):
            raise ValueError(f"days_from must be 'camera' or 'robot_sim', got {self.days_from!r}")
        if self.join_wait_s < 0:
            raise ValueError(f"join_wait_s must be >= 0, got {self.join_wait_s}")
        if self.max_days is not None and self.max_days < 1:
            raise ValueError(f"max_days must be at least 1, got {self.max_days}")
