"""The days an evaluation runs on: generated per seed from a routine, or read from a folder.

A generated chain is a training day (the paper's first visited day, from which the
memory is built) plus days 1..N, with the routine's day variants and the evaluation's
perception noise; seed ``s`` gives the same days every time, so a run that resumes finds
them already written.

Which variant each day plays (``DAY_ORDERS``): 'listed', the default, plays the routine's
``days`` list as written for every seed; 'rotated' starts seed ``s``'s days ``s`` places
into the list, so that over as many seeds as the list has entries every day index plays
every variant once. The routines list their days from the routine as written (the training
day's variant) to the fastest day, so in the listed order a day's index and its difficulty
go together, and day 5 against day 1 measures the days as much as the memory (measured on
Scenario B, 10 seeds: the memory frozen after the training day scores 0.85 on day 1 and
0.73 on day 5). The rotated order separates the two, and also shows what the listed order
hides: a memory that met the variants in another order.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from pam.day import Day, DayFormatError, load_day
from pam.sim.generate import RenderConfig, generate_day
from pam.sim.perception import REALISTIC_NOISE, Perception
from pam.sim.routine import Routine, load_routine

# The evaluation's perception model (pam.sim.perception.REALISTIC_NOISE): fixed before any
# result was seen; change it with `pam eval --miss/--late/--spurious/--state-late/--glitches`,
# never per finding.
EVAL_NOISE = REALISTIC_NOISE
EVAL_PERCEPTION = Perception(EVAL_NOISE)
TRAINING_SEED_OFFSET = 1000
DAY_ORDERS = ("listed", "rotated")


@dataclass(frozen=True)
class DayChain:
    training: Day | None
    days: tuple[Day, ...]
    training_is_day1: bool = False


def variant_slug(perception: Perception) -> str:
    """The folder a perception variant's generated days live in."""
    name = perception.to_json()["captions"]
    return f"{name}{'' if perception.structured else '-caption-only'}"


@dataclass(frozen=True)
class DaySpec:
    """One day of a generated chain: where it lives and how it is drawn."""

    folder: Path  # the chain's training/ or days/ folder; the day is folder/day_NN
    day: int
    seed: int
    variant: str

    @property
    def path(self) -> Path:
        return self.folder / f"day_{self.day:02d}"


def chain_specs(
    routine: Routine,
    n_days: int,
    seed: int,
    root: Path,
    variants: list[str] | None = None,
    order: str = "listed",
) -> tuple[DaySpec, tuple[DaySpec, ...]]:
    """The training day and days 1..N of seed ``seed`` under ``root/seed_<s>``: the
    ``variants`` given, else the routine's ``days`` in ``order`` (:data:`DAY_ORDERS`). The
    training day is always the list's first variant."""
    if order not in DAY_ORDERS:
        raise ValueError(f"day order must be one of {', '.join(DAY_ORDERS)}, got {order!r}")
    base = Path(root) / f"seed_{seed}"
    shift = seed if order == "rotated" else 0
    names = [
        variants[(d - 1) % len(variants)] if variants else routine.day_variant(d + shift)
        for d in range(1, n_days + 1)
    ]
    training = DaySpec(base / "training", 1, seed + TRAINING_SEED_OFFSET, routine.day_variant(1))
    days = tuple(DaySpec(base / "days", d, seed, names[d - 1]) for d in range(1, n_days + 1))
    return training, days


def ensure_day(
    routine: Routine,
    spec: DaySpec,
    *,
    perception: Perception = EVAL_PERCEPTION,
    render: RenderConfig | None = None,
) -> Day:
    """The day of ``spec``: read back when it is already there as asked, else generated."""
    if spec.path.exists():
        try:
            loaded = load_day(spec.path, check_frames=render is not None)
            if (
                (loaded.rendered or render is None)
                and loaded.meta.get("perception") == perception.to_json()
                and loaded.truth.annotation.get("variant") == spec.variant
            ):
                return loaded
        except DayFormatError:
            pass  # an older or broken folder, other perception or variant: write it again
        shutil.rmtree(spec.path)
    generate_day(
        routine,
        spec.day,
        spec.seed,
        spec.folder,
        render=render,
        perception=perception,
        variant=spec.variant,
    )
    return load_day(spec.path, check_frames=render is not None)


def generated_chain(
    routine: Routine | str | Path,
    n_days: int,
    seed: int,
    root: Path,
    *,
    perception: Perception = EVAL_PERCEPTION,
    render: RenderConfig | None = None,
    variants: list[str] | None = None,
    order: str = "listed",
) -> DayChain:
    """Generate (or reuse) ``root/seed_<s>/{training,days}/day_NN`` (see :func:`chain_specs`)."""
    if not isinstance(routine, Routine):
        routine = load_routine(routine)
    training, days = chain_specs(routine, n_days, seed, root, variants, order)
    return DayChain(
        training=ensure_day(routine, training, perception=perception, render=render),
        days=tuple(ensure_day(routine, d, perception=perception, render=render) for d in days),
    )


def folder_chain(root: Path, n_days: int | None = None) -> DayChain:
    """Recorded days: ``root/day_NN`` (and ``root/day_00`` for training, if present).

    Every evaluation day must have its truth (labels, task occurrences) to be scored; it is
    checked here, before anything runs. The training day needs only its perceived part."""
    root = Path(root)
    if not root.is_dir():
        raise DayFormatError(root, "no such folder" if not root.exists() else "not a folder")
    folders = sorted(p for p in root.iterdir() if p.is_dir() and p.name.startswith("day_"))
    if not folders:
        raise DayFormatError(root, "no day_NN folders")
    training = None
    if folders[0].name == "day_00":
        training = load_day(folders.pop(0), check_frames=False)
    days = tuple(load_day(p, check_frames=False) for p in folders[: n_days or len(folders)])
    if not days:
        raise DayFormatError(root, "only a training day (day_00), no evaluation days")
    for d in days:
        _ = d.truth  # raises DayFormatError naming the file when it is missing or broken
    if training is None:
        return DayChain(training=days[0], days=days, training_is_day1=True)
    return DayChain(training=training, days=days)
