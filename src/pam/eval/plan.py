"""What one `pam eval` run does, cut into jobs that run on one core or several.

A run is a list of chains: (experiment, condition, seed) replayed over that seed's days.
Chains do not share anything but their days, which are generated first, once each; so
the run goes in three phases, each a set of independent jobs:

1. every generated day that is not already on disk (a day ~ one simulated morning);
2. every chain of the main experiment, the other perception variants, the routine
   change, the transfer's source and, with ``--closed-loop``, the main experiment's
   chains lived closed loop (each lives its own days as it goes, so phase 1 has none of
   them but their training day, which is the main experiment's);
3. the transfer's chains, which start from the source chain's last memory.

``--jobs N`` runs each phase's jobs on N worker processes (spawned, one embedding model
each, one torch thread each), the costliest first (``longest_first``), each worker reading
a day from disk once; ``--jobs 1`` runs them in this process, in the same order. What each
phase cost (wall and CPU seconds) goes into metrics.json (``Runner.phases``).
The result does not depend on N: every chain writes its own memory key, records are
appended whole under a file lock and sorted when the run is written, and embeddings are
computed on one thread everywhere in the evaluation.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import queue as queue_mod
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pam.eval.conditions import MAIN, Condition, transfer_conditions
from pam.eval.datasets import DayChain, DaySpec, chain_specs, ensure_day, variant_slug
from pam.sim.generate import generate_day

# The conditions the routine-change experiment runs (those of --conditions among them):
# the evolving memories that should adapt, the frozen one that should not, and zero-shot
# for reference.
CHANGE_CONDITIONS = ("zero_shot", "list", "fsm", "fsm_frozen")
# The experiment of the main experiment's chains lived closed loop (``--closed-loop``).
CLOSED_MAIN = "closed:main"


@dataclass(frozen=True)
class RoutineChange:
    """Days ``day``..N switch to ``variant`` (the paper's routine change, section 4.4)."""

    day: int
    variant: str

    @property
    def experiment(self) -> str:
        return f"change:{self.variant}@{self.day}"

    def day_variants(self, routine, n_days: int) -> list[str]:
        return [
            routine.day_variant(d) if d < self.day else self.variant for d in range(1, n_days + 1)
        ]


@dataclass(frozen=True)
class EvalPlan:
    """Everything a worker needs to run any job of the run (picklable)."""

    out: Path
    days: int
    seeds: int
    backend: str  # 'embedded' or 'vlm'
    conditions: tuple[str, ...]
    variants: tuple[tuple[str, Any], ...]  # (experiment, Perception); the first is 'main'
    render: Any = None  # RenderConfig, when a condition needs frames
    needs_frames: bool = False
    routine: Any = None  # Routine; None for recorded days
    source: Any = None  # Routine of the transfer's source
    change: RoutineChange | None = None
    recorded: DayChain | None = None
    memory_addr: str | None = None
    vlm: dict[str, str] = field(default_factory=dict)  # base_url, model, api_key
    closed_loop: bool = False  # also live the main experiment's days closed loop
    # Every model-backed condition asks its model only on ticks with news
    # (``pam.predictor.gate``); the baselines without a model (LIT) or with their own
    # change detector (event-driven) are left as they are.
    gate: bool = False
    # Which variant each generated day plays (pam.eval.datasets.DAY_ORDERS); the routine
    # change's days keep the listed order up to the change.
    day_order: str = "listed"

    # -- the chains ----------------------------------------------------------------------

    def root(self, routine, perception, change: bool = False) -> Path:
        root = self.out / "days" / routine.name / variant_slug(perception)
        if change:  # the routine change: its own folder of days
            assert self.change is not None
            root = root / f"change-{self.change.variant}-day{self.change.day}"
        return root

    def specs(self, key: ChainKey) -> tuple[Any, Any, DaySpec, tuple[DaySpec, ...]]:
        """(routine, perception, training spec, day specs) of a chain's days."""
        perception = dict(self.variants)[key.perception]
        routine = self.source if key.source else self.routine
        names = None
        if key.change:
            assert self.change is not None
            names = self.change.day_variants(routine, self.days)
        root = self.root(routine, perception, key.change)
        training, days = chain_specs(routine, self.days, key.seed, root, names, self.day_order)
        return routine, perception, training, days

    def closed_root(self, routine, perception, condition: str, seed: int) -> Path:
        """Where a condition's closed-loop days of one seed live (day_NN under it)."""
        slug = variant_slug(perception)
        return self.out / "days" / routine.name / "closed" / slug / condition / f"seed_{seed}"

    def render_for(self, which: int):
        """The render of a chain's day (``which`` -1: the training day). Only a VLM
        reflector reads the training day's frames; the embedded one needs none."""
        return self.render if which >= 0 or self.backend == "vlm" else None

    def frames_for(self, cond: Condition) -> bool:
        return self.backend == "vlm" or (self.needs_frames and cond.predictor == "event_driven")

    def chain_jobs(self, seed: int) -> list[ChainJob]:
        """Phase 2: the chains of one seed that need no other chain."""
        names = self.conditions
        jobs = [
            ChainJob(exp, name, ChainKey(seed, exp)) for exp, _ in self.variants for name in names
        ]
        if self.closed_loop:
            jobs += [
                ChainJob(CLOSED_MAIN, name, ChainKey(seed, "main"), closed=True) for name in names
            ]
        if self.change is not None:
            jobs += [
                ChainJob(self.change.experiment, n, ChainKey(seed, "main", change=True))
                for n in names
                if n in CHANGE_CONDITIONS
            ]
        if self.source is not None:
            jobs.append(
                ChainJob(f"source:{self.source.name}", "fsm", ChainKey(seed, "main", source=True))
            )
        return jobs

    def transfer_experiment(self) -> str:
        dst = self.routine.name if self.routine is not None else "days"
        return f"transfer:{self.source.name}->{dst}"

    def total_days(self) -> int:
        """Day replays in the whole run (the progress bar's total)."""
        per_seed = len(self.chain_jobs(0)) + (4 if self.source is not None else 0)
        return self.seeds * self.days * per_seed


@dataclass(frozen=True)
class ChainKey:
    """Which days a chain runs on."""

    seed: int
    perception: str  # the experiment of the perception variant ('main', 'wording:x', ...)
    change: bool = False
    source: bool = False


@dataclass(frozen=True)
class ChainJob:
    experiment: str
    condition: str
    days: ChainKey
    start: Any = None  # transfer: the source chain's last Memory
    closed: bool = False  # lives its own days closed loop (the training day is the key's)


# -- what a worker does ------------------------------------------------------------------

_WORKER: dict[str, Any] = {}


def _backends(plan: EvalPlan):
    """This process's predictor and reflector factories (one embedding model per process)."""
    which = (plan.backend, tuple(sorted(plan.vlm.items())), plan.gate)
    cached = _WORKER.get("backends")
    if cached is not None and cached[0] == which:
        return cached[1]
    from pam.eval.runner import default_predictor
    from pam.predictor.factory import make_predictor
    from pam.reflector.factory import make_reflector

    if plan.backend == "embedded":
        from pam.predictor.matcher import Embedder

        embedder = Embedder()
        made = (
            default_predictor(embedder),
            lambda kind, cat: make_reflector(kind, cat, embedder=embedder),
        )
    else:
        from pam.vlm.chat import VlmConfig

        cfg, rcfg = VlmConfig(**plan.vlm), VlmConfig.for_reflector(**plan.vlm)

        def predictor(cond, catalog, memory):
            baseline = None if cond.predictor == "memory" else cond.predictor
            return make_predictor(catalog, memory, backend="vlm", baseline=baseline, vlm=cfg)

        made = predictor, lambda kind, cat: make_reflector(kind, cat, backend="vlm", vlm=rcfg)
    if plan.gate:
        made = _gated(made[0]), made[1]
    _WORKER["backends"] = (which, made)
    return made


def _gated(make):
    """The predictor factory ``make`` with a gate in front of each model-backed predictor."""
    from pam.predictor.gate import GatedPredictor

    def make_gated(cond: Condition, catalog, memory):
        made = make(cond, catalog, memory)
        return GatedPredictor(made) if cond.predictor == "memory" else made

    return make_gated


def open_store(plan: EvalPlan):
    if plan.memory_addr:
        from pam.memory.client import RemoteMemoryStore

        return RemoteMemoryStore(plan.memory_addr)
    from pam.memory.sqlite_store import SqliteMemoryStore

    return SqliteMemoryStore(plan.out / "memory.db")


def _store(plan: EvalPlan):
    store = _WORKER.get("store")
    if store is None or _WORKER.get("store_for") != (plan.out, plan.memory_addr):
        store = _WORKER["store"] = open_store(plan)
        _WORKER["store_for"] = (plan.out, plan.memory_addr)
    return store


def _chain(plan: EvalPlan, key: ChainKey) -> DayChain:
    if plan.recorded is not None and not key.source:
        return plan.recorded
    chains = _WORKER.setdefault("chains", {})
    cache_key = (plan.out, key)
    if cache_key not in chains:
        routine, perception, training, days = plan.specs(key)
        chains[cache_key] = DayChain(
            training=ensure_day(
                routine, training, perception=perception, render=plan.render_for(-1)
            ),
            days=tuple(
                ensure_day(routine, d, perception=perception, render=plan.render) for d in days
            ),
        )
    return chains[cache_key]


def generate_job(plan: EvalPlan, key: ChainKey, which: int) -> None:
    """Phase 1: one day of a chain on disk (``which``: -1 the training day, else day index)."""
    routine, perception, training, days = plan.specs(key)
    spec = training if which < 0 else days[which]
    # Only written here: the chains read it (and check it) when they run.
    generate_day(
        routine,
        spec.day,
        spec.seed,
        spec.folder,
        render=plan.render_for(which),
        perception=perception,
        variant=spec.variant,
    )


def run_job(plan: EvalPlan, job: ChainJob, progress: Callable[[int], None]) -> Any:
    """Phases 2 and 3: one chain; returns its last Memory (or None)."""
    from pam.eval.runner import Evaluation

    predictor, reflector = _backends(plan)
    ev = Evaluation(
        plan.out, _store(plan), predictor, reflector, experiment=job.experiment, progress=progress
    )
    if job.experiment.startswith("transfer:"):
        assert plan.source is not None
        by_name = {c.name: c for c in transfer_conditions(job.start, plan.source.name)}
        cond = by_name[job.condition]
    else:
        cond = MAIN[job.condition]
    frames = plan.frames_for(cond)
    if job.closed:
        from pam.eval.closed_loop import ClosedDays, closed_specs

        routine, perception, training_spec, specs = plan.specs(job.days)
        training = ensure_day(routine, training_spec, perception=perception, render=plan.render)
        root = plan.closed_root(routine, perception, cond.name, job.days.seed)
        days = ClosedDays(
            routine,
            closed_specs(root, specs),
            perception=perception,
            render=plan.render if frames else None,
        )
        return ev.run_chain(cond, job.days.seed, training, days, frames=frames).final_memory
    chain = _chain(plan, job.days)
    result = ev.run_chain(cond, job.days.seed, chain.training, chain.days, frames=frames)
    return result.final_memory


def close_worker() -> None:
    store = _WORKER.pop("store", None)
    if store is not None:
        store.close()


# -- running the phases --------------------------------------------------------------------


@dataclass
class PhaseTime:
    """What one phase cost: wall seconds, and CPU seconds of its jobs (all workers')."""

    jobs: int = 0
    wall_s: float = 0.0
    cpu_s: float = 0.0

    def to_json(self) -> dict[str, float | int]:
        return {"jobs": self.jobs, "wall_s": round(self.wall_s, 2), "cpu_s": round(self.cpu_s, 2)}


class Runner:
    """Runs the jobs of each phase, here (jobs=1) or on worker processes; ``phases`` says
    what each phase cost."""

    def __init__(self, jobs: int, bar: Any) -> None:
        self.jobs = jobs
        self.bar = bar
        self._pool: ProcessPoolExecutor | None = None
        self._queue: Any = None
        self.phases: dict[str, PhaseTime] = {}

    def __enter__(self) -> Runner:
        if self.jobs > 1:
            ctx = multiprocessing.get_context("spawn")
            self._queue = ctx.Queue()
            self._pool = ProcessPoolExecutor(
                self.jobs, mp_context=ctx, initializer=_init_worker, initargs=(self._queue,)
            )
        else:
            _one_thread()
        return self

    def __exit__(self, *exc: object) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._drain()
        close_worker()

    def map(self, phase: str, fn: Callable[..., Any], calls: Sequence[tuple]) -> list[Any]:
        """``fn(*call)`` for every call, in order of ``calls``; worker errors re-raised here.
        The phase's wall and CPU time are added to ``phases[phase]``."""
        start = time.perf_counter()
        if self._pool is None:
            progress = self.bar.update if fn is run_job else None
            timed = [_timed(fn, call, progress) for call in calls]
        else:
            futures: list[Future] = [self._pool.submit(_in_worker, fn, call) for call in calls]
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                self._drain()
                for f in done:
                    f.result()  # the first failure stops the run, with the worker's error
            timed = [f.result() for f in futures]
        spent = self.phases.setdefault(phase, PhaseTime())
        spent.jobs += len(calls)
        spent.wall_s += time.perf_counter() - start
        spent.cpu_s += sum(cpu for _, cpu in timed)
        return [result for result, _ in timed]

    def _drain(self) -> None:
        while self._queue is not None:
            try:
                self.bar.update(self._queue.get_nowait())
            except queue_mod.Empty:
                return


def _one_thread() -> None:
    """One torch thread: the same embeddings (to the last bit) whatever --jobs is."""
    try:
        import torch
    except ImportError:  # the VLM backend needs no torch
        return
    torch.set_num_threads(1)


def _init_worker(progress_queue: Any) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER["queue"] = progress_queue
    _one_thread()


def _timed(fn: Callable[..., Any], call: tuple, progress: Any) -> tuple[Any, float]:
    """``fn(*call)`` (with ``progress`` last when given) and the CPU seconds it took here."""
    start = time.process_time()
    result = fn(*call) if progress is None else fn(*call, progress)
    return result, time.process_time() - start


def _in_worker(fn: Callable[..., Any], call: tuple) -> tuple[Any, float]:
    return _timed(fn, call, _WORKER["queue"].put if fn is run_job else None)


def run_plan(plan: EvalPlan, jobs: int, bar: Any) -> dict[str, PhaseTime]:
    """The whole run, phase by phase; what each phase cost (generate, replay, transfer)."""
    with Runner(jobs, bar) as runner:
        keys = [k for k in _day_keys(plan) if plan.recorded is None or k.source]
        bar.set_description("generating days")
        missing = [
            (plan, key, which)
            for key in keys
            for which in range(-1, plan.days)
            if not _ready(plan, key, which)
        ]
        # Rendered days first: the unrendered training days fill the cores' last gaps.
        missing.sort(key=lambda call: plan.render_for(call[2]) is not None, reverse=True)
        runner.map("generate", generate_job, missing)
        bar.set_description(f"replaying days ({jobs} at a time)" if jobs > 1 else "replaying days")
        phase2 = longest_first(
            plan, [job for seed in range(plan.seeds) for job in plan.chain_jobs(seed)]
        )
        results = runner.map("replay", run_job, [(plan, job) for job in phase2])
        if plan.source is not None:
            last = {
                job.days.seed: memory
                for job, memory in zip(phase2, results, strict=True)
                if job.experiment.startswith("source:")
            }
            exp = plan.transfer_experiment()
            phase3 = [
                (plan, ChainJob(exp, c.name, ChainKey(seed, "main"), start=last[seed]))
                for seed in range(plan.seeds)
                for c in transfer_conditions(None, plan.source.name)
            ]
            runner.map("transfer", run_job, phase3)
    return runner.phases


def longest_first(plan: EvalPlan, jobs: Sequence[ChainJob]) -> list[ChainJob]:
    """The chains of phase 2, the costliest first, so that no core is left with a long chain
    while the other has nothing to do. Costliest: a chain that lives its own days (it
    simulates them), then one that reads frames (the event-driven baseline decodes and scores
    every frame), one whose memory is reflected on every night, one with a memory, and LIT
    (no model at all) last; the order of ``jobs`` among equals."""

    def cost(job: ChainJob) -> tuple[bool, ...]:
        cond = MAIN[job.condition]
        memory = cond.memory_kind is not None
        frames = plan.frames_for(cond)
        return job.closed, frames, memory and cond.evolving, memory, cond.predictor != "lit"

    return sorted(jobs, key=cost, reverse=True)


def _day_keys(plan: EvalPlan) -> list[ChainKey]:
    keys = {job.days for seed in range(plan.seeds) for job in plan.chain_jobs(seed)}
    return sorted(keys, key=lambda k: (k.seed, k.perception, k.change, k.source))


def _ready(plan: EvalPlan, key: ChainKey, which: int) -> bool:
    """Whether a day is on disk as this run wants it (its meta.json says so)."""
    _, perception, training, days = plan.specs(key)
    spec = training if which < 0 else days[which]
    try:
        meta = json.loads((spec.path / "meta.json").read_text())
    except (OSError, ValueError):
        return False
    rendered = bool(meta.get("rendered")) or plan.render_for(which) is None
    return rendered and meta.get("perception") == perception.to_json()


def default_jobs(plan: EvalPlan) -> int:
    """Both cores for the embedded backend's multi-seed runs; one otherwise."""
    if plan.backend != "embedded" or plan.seeds < 2 or plan.recorded is not None:
        return 1
    return max(1, min(os.cpu_count() or 1, 4))


def sort_records(records: Iterable[dict]) -> list[dict]:
    """Records in one order whatever the jobs' timing was."""
    return sorted(records, key=lambda r: (r["experiment"], r["condition"], r["seed"], r["day"]))
