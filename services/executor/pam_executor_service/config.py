"""``ExecutorServiceConfig``: everything the executor service needs, validated on construction."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path

from pam.address import split_addr
from pam.bus.session import ZenohConfig

DEFAULT_ADDR = "127.0.0.1:50061"
SCENARIOS = ("scenario_a", "scenario_b")  # the shipped catalogues with a standalone tabletop
POLICIES = ("skill", "lerobot")
WORLDS = ("tabletop", "robot_sim")
ARMS = ("scripted", "bus")


def _one_of(name: str, value: str, known: tuple[str, ...]) -> None:
    if value not in known:
        close = difflib.get_close_matches(value, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"{name} must be one of {', '.join(known)}, got {value!r}{hint}")


@dataclass(frozen=True)
class ExecutorServiceConfig:
    """Settings of one executor service process.

    Example: ``ExecutorServiceConfig(addr="127.0.0.1:0", policy="lerobot",
    checkpoint=Path("outputs/train/pretrained_model"))``.
    """

    # Where to listen. Loopback by default: dispatch moves a real arm in deployment.
    addr: str = DEFAULT_ADDR
    # The task catalogue, and the tabletop objects that go with it.
    scenario: str = "scenario_a"
    # 'skill' (the embedded controller, no model) or 'lerobot' (a checkpoint directory).
    policy: str = "skill"
    # A LeRobot pretrained_model directory (config.json, model.safetensors, processors).
    checkpoint: Path | None = None
    # Torch device of the LeRobot policy ('cpu', 'cuda'); the skill ignores it.
    device: str = "cpu"
    # Jitters the objects' start poses; None keeps the nominal layout.
    seed: int | None = None
    # Simulated seconds a task may take before it fails with a timeout.
    max_task_time: float = 40.0
    # Worker threads. Each open WatchTasks stream holds one for its whole life.
    max_workers: int = 16
    # Seconds in-flight calls get to finish on SIGTERM/SIGINT before they are cancelled.
    grace_s: float = 2.0
    # 'tabletop': the standalone FR3 scene, physics in this process. 'robot_sim': act on the
    # simulated desk of a robot_sim service over Zenoh (its arm carries the task out).
    world: str = "tabletop"
    # The robot name in Zenoh keys, and how to join the bus (world 'robot_sim').
    robot: str = "desk"
    zenoh: ZenohConfig = field(default_factory=ZenohConfig)
    # World 'robot_sim' only. 'scripted': robot_sim's scripted arm does the task (asked on
    # sim/pick_place). 'bus': the policy drives robot_sim's physical FR3 (robot_sim
    # --arm physical) over the bus alone: RobotState (and, for a LeRobot policy, the camera
    # frames) in, ArmCommand out at 20 Hz.
    arm: str = "scripted"
    # Arm 'bus' with the skill: each task that succeeds becomes an episode of a new
    # LeRobotDataset (v3) here (it must not exist yet), finalised on shutdown; the
    # demonstrations a LeRobot policy is trained on, recorded from the live robot.
    record_demos: Path | None = None
    # (width, height) of the recorded images; the latest frames are resized to it.
    record_size: tuple[int, int] = (128, 96)

    def __post_init__(self) -> None:
        split_addr(self.addr, DEFAULT_ADDR)
        _one_of("scenario", self.scenario, SCENARIOS)
        _one_of("policy", self.policy, POLICIES)
        _one_of("world", self.world, WORLDS)
        _one_of("arm", self.arm, ARMS)
        if self.arm == "bus" and self.world != "robot_sim":
            raise ValueError("arm 'bus' drives robot_sim's arm: it needs world 'robot_sim'")
        if self.world == "robot_sim" and self.policy != "skill" and self.arm != "bus":
            raise ValueError(
                f"policy {self.policy!r} on world 'robot_sim' needs arm 'bus' (robot_sim "
                "--arm physical): robot_sim's scripted arm runs no policy"
            )
        if self.record_demos is not None:
            object.__setattr__(self, "record_demos", Path(self.record_demos))
            if self.arm != "bus" or self.policy != "skill":
                raise ValueError(
                    "record_demos records the skill driving robot_sim's arm: it needs world "
                    "'robot_sim', arm 'bus' and policy 'skill' (the standalone tabletop "
                    "records with python -m pam.executor.demos)"
                )
            if self.record_demos.exists():
                raise ValueError(
                    f"record_demos directory already exists: {str(self.record_demos)!r} "
                    "(a new dataset needs a new directory)"
                )
        w, h = self.record_size
        if not (16 <= w <= 1024 and 16 <= h <= 1024):
            raise ValueError(f"record_size must be in 16..1024 per side, got {w}x{h}")
        if self.policy == "lerobot":
            if self.checkpoint is None:
                raise ValueError("policy 'lerobot' needs a checkpoint directory (--checkpoint DIR)")
            object.__setattr__(self, "checkpoint", Path(self.checkpoint))
            if not Path(self.checkpoint).is_dir():
                raise ValueError(f"checkpoint directory not found: {str(self.checkpoint)!r}")
        elif self.checkpoint is not None:
            raise ValueError("a checkpoint goes with policy 'lerobot', not 'skill'")
        if not 0 < self.max_task_time <= 3600:
            raise ValueError(f"max_task_time must be in (0, 3600] s, got {self.max_task_time}")
        if not 1 <= self.max_workers <= 1024:
            raise ValueError(f"max_workers must be between 1 and 1024, got {self.max_workers}")
        if not 0 <= self.grace_s <= 60:
            raise ValueError(f"grace_s must be between 0 and 60 seconds, got {self.grace_s}")
