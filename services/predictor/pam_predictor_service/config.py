"""The predictor service's configuration, validated where it is built."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pam.bus.session import ZenohConfig


@dataclass(frozen=True)
class PredictorServiceConfig:
    routine: str = "scenario_a"  # whose task catalogue to use (a shipped name or a file)
    robot: str = "desk"  # the robot name in every Zenoh key
    memory_addr: str | None = None  # memory service HOST:PORT; None: no memory (zero-shot)
    memory_tls_ca: Path | None = None  # speak TLS to the memory service, trusting this CA (PEM)
    memory_user: str = "demo"
    memory_name: str = "fsm"
    executor_addr: str | None = None  # executor service HOST:PORT; None: decide, never dispatch
    backend: str = "embedded"  # "embedded" (scene events + embeddings) or "vlm"
    vlm_url: str = "http://127.0.0.1:8000/v1"
    vlm_model: str = "Qwen/Qwen3.5-27B-FP8"
    vlm_api_key: str = ""
    # Bound on one VLM call, however the server answers (a stalled or dribbling body); a
    # decision later than this is stale anyway, and the ticks it took are skipped.
    vlm_deadline_s: float = 10.0
    unhealthy_after: int = 5  # consecutive backend errors before the liveliness token is withdrawn
    max_ticks: int | None = None  # stop after this many ticks (tests, CI)
    gate: bool = False  # ask the backend only on ticks with news (pam.predictor.gate)
    # s from dispatch until the robot holds the object: a task the person usually does
    # themselves sooner is not started (pam.predictor.step); 0 starts every task.
    start_lead_s: float = 0.0
    # Test-only: wall seconds slept before each decision, a slow backend stand-in (lockstep
    # must decide the same windows however slow the predictor is).
    tick_delay_s: float = 0.0
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)

    def __post_init__(self) -> None:
        if self.memory_tls_ca is not None and not Path(self.memory_tls_ca).is_file():
            raise ValueError(f"memory_tls_ca file not found: {str(self.memory_tls_ca)!r}")
        if self.backend not in ("embedded", "vlm"):
            raise ValueError(f"backend must be 'embedded' or 'vlm', got {self.backend!r}")
        if self.backend == "vlm":  # the server's settings, checked before anything starts
            from pam.vlm.chat import VlmConfig

            VlmConfig(
                base_url=self.vlm_url,
                model=self.vlm_model,
                api_key=self.vlm_api_key,
                deadline_s=self.vlm_deadline_s,
            )
        for name in ("memory_addr", "executor_addr"):
            addr = getattr(self, name)
            if addr is not None and (":" not in addr or not addr.rsplit(":", 1)[1].isdigit()):
                raise ValueError(f"{name} must be HOST:PORT, got {addr!r}")
        if self.unhealthy_after < 1:
            raise ValueError(f"unhealthy_after must be at least 1, got {self.unhealthy_after}")
        if not 0 <= self.start_lead_s <= 120:
            raise ValueError(f"start_lead_s must be in [0, 120], got {self.start_lead_s}")
        if not 0 <= self.tick_delay_s <= 60:
            raise ValueError(f"tick_delay_s must be in [0, 60], got {self.tick_delay_s}")
        if self.max_ticks is not None and self.max_ticks < 1:
            raise ValueError(f"max_ticks must be at least 1, got {self.max_ticks}")
