"""The paper's multi-day protocol (section 4.1, appendices B-D), run in one process.

For each condition and seed: the memory is built from a training day (the paper's
first visited day), then days 1..N are replayed in order; every tick the predictor
decides, the safety rules filter, and the result is scored per frame. After each day the
reflector writes the next memory version through a ``MemoryStore`` (SQLite in the output
folder, or the memory service), so the chain can be inspected with ``pam memory`` and a
run that is interrupted resumes where it stopped: finished days are read back from
``records.jsonl`` and the memory for the next day from the store.
"""

from __future__ import annotations

import fcntl
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from pam import datafile
from pam.datafile import DataFileError
from pam.day import Day
from pam.eval.conditions import Condition
from pam.eval.metrics import Occurrence, first_fires, frame_metrics, mean_delay
from pam.memory import codec, diff
from pam.memory.catalog import TaskCatalog
from pam.memory.model import Memory
from pam.memory.store import MemoryKey, MemoryStore, NotFound
from pam.perception import RobotOutcome
from pam.predictor.factory import make_predictor
from pam.predictor.gate import calls_since, model_calls
from pam.predictor.prediction import TaskPredictor
from pam.predictor.replay import replay
from pam.reflector.reflection import Reflection, Reflector

PredictorFactory = Callable[[Condition, TaskCatalog, Memory | None], TaskPredictor]
ReflectorFactory = Callable[[str, TaskCatalog], Reflector]


@dataclass(frozen=True)
class DayRun:
    """One day of one condition: per-frame output, and what it cost."""

    pred: list[int]  # after the safety rules (what the robot would do)
    raw: list[int]  # what the predictor said
    times: list[float]
    errors: int
    wall_s: float
    calls: int
    closed: bool = False  # lived closed loop: the robot acted, its outcomes are in the day

    def dispatches(self, day: Day) -> tuple[RobotOutcome, ...]:
        """What the robot would have dispatched (the day is replayed: nothing moved)."""
        return tuple(
            RobotOutcome(t, k, day.catalog[k].action, "dispatched")
            for t, k in zip(self.times, self.pred, strict=True)
            if k >= 0
        )


def replay_day(predictor: TaskPredictor, day: Day, *, frames: bool = False) -> DayRun:
    """Every tick of the day through ``predictor`` and the safety rules (perceived inputs only)."""
    start = time.perf_counter()
    before = model_calls(predictor)
    decisions = replay(predictor, day, frames=frames)
    return DayRun(
        pred=[d.task_index for d in decisions],
        raw=[d.prediction.task_index for d in decisions],
        times=[d.t for d in decisions],
        errors=sum(d.prediction.error is not None for d in decisions),
        wall_s=time.perf_counter() - start,
        calls=calls_since(predictor, before, len(decisions)),  # a gate counts its own
    )


class DaySource(Protocol):
    """Days 1..N of a chain, as a condition's predictor lives them."""

    @property
    def scenario(self) -> str: ...

    @property
    def catalog(self) -> TaskCatalog: ...

    def __len__(self) -> int: ...

    def play(self, d: int, predictor: TaskPredictor, *, frames: bool = False) -> tuple[Day, DayRun]:
        """Day ``d`` (1-based) with ``predictor`` deciding: the day to score, and the run.

        Called once per day, in order, after the memory for day ``d`` is known."""
        ...


class ReplayedDays:
    """Open loop: days recorded or generated once, replayed the same for every condition."""

    def __init__(self, days: Sequence[Day]) -> None:
        if not days:
            raise ValueError("a chain needs at least one day")
        self.days = tuple(days)

    @property
    def scenario(self) -> str:
        return self.days[0].meta.get("routine", "days")

    @property
    def catalog(self) -> TaskCatalog:
        return self.days[0].catalog

    def __len__(self) -> int:
        return len(self.days)

    def play(self, d: int, predictor: TaskPredictor, *, frames: bool = False) -> tuple[Day, DayRun]:
        day = self.days[d - 1]
        return day, replay_day(predictor, day, frames=frames)


def score(day: Day, run: DayRun) -> dict[str, Any]:
    """The record fields of metrics.json for one day (names are a stable contract).

    The only place the evaluation reads the day's truth (labels and task occurrences)."""
    n = len(day.catalog)
    truth = day.truth.label_indices(day.catalog)
    m = frame_metrics(truth, run.pred, n)
    occ = [
        Occurrence(task=o.task_index, start_s=o.appropriate_from, end_s=o.deadline)
        for o in day.truth.occurrences
    ]
    fires = first_fires(occ, list(zip(run.times, run.pred, strict=True)))
    per_class = {day.catalog.label_of(c): s.to_dict() for c, s in m.classes.items()}
    return {
        "precision": m.precision,
        "recall": m.recall,
        "f1": m.f1,
        "no_act_precision": m.no_act.precision,
        "no_act_recall": m.no_act.recall,
        "no_act_f1": m.no_act.f1,
        "accuracy": m.accuracy,
        "first_fire_delay_s": mean_delay(fires),
        "fires": [
            {
                "task": day.catalog.label_of(f.occurrence.task),
                "start_s": f.occurrence.start_s,
                "delay_s": f.delay_s,
                "missed": f.missed,
            }
            for f in fires
        ],
        "per_class": per_class,
        "n_frames": len(truth),
    }


def default_predictor(embedder: Any = None) -> PredictorFactory:
    """The embedded backend, with every baseline; one embedder shared by all of them."""

    def make(cond: Condition, catalog: TaskCatalog, memory: Memory | None) -> TaskPredictor:
        baseline = None if cond.predictor == "memory" else cond.predictor
        return make_predictor(catalog, memory, baseline=baseline, embedder=embedder)

    return make


def _tokens(predictor: TaskPredictor) -> dict[str, int | None]:
    """Token counts where the backend reports them (the VLM client); None otherwise."""
    stats = getattr(predictor, "stats", None)
    if stats is None or not hasattr(stats, "prompt_tokens"):
        return {"prompt_tokens": None, "completion_tokens": None}
    return {"prompt_tokens": stats.prompt_tokens, "completion_tokens": stats.completion_tokens}


def _add_reflection(rec: dict[str, Any], r: Reflection) -> None:
    """Count a reflection's calls and tokens in the day's record (the build on day 1, the
    night's update): the record's ``prompt_tokens`` / ``completion_tokens`` are every model
    call's, ``reflect_*`` the reflector's share; a failure is counted in ``reflection_failures``."""
    rec["model_calls"] += r.calls
    rec["reflection_failures"] += r.error is not None
    for kind in ("prompt_tokens", "completion_tokens"):
        n = getattr(r, kind)
        rec[f"reflect_{kind}"] += n
        if n or rec[kind] is not None:
            rec[kind] = (rec[kind] or 0) + n


def _memory_size(m: Memory | None) -> dict[str, int]:
    if m is None:
        return {"memory_states": 0, "memory_rules": 0, "memory_clauses": 0, "memory_transitions": 0}
    states = getattr(m, "states", ())
    return {
        "memory_states": len(states),
        "memory_rules": m.n_rules,
        "memory_clauses": sum(len(r.clauses) for _, r in m.iter_rules()),
        "memory_transitions": sum(len(s.next) for s in states),
    }


@dataclass
class ChainResult:
    records: list[dict[str, Any]] = field(default_factory=list)
    final_memory: Memory | None = None


class Evaluation:
    """Runs condition x seed chains over day folders and appends records to ``records.jsonl``."""

    def __init__(
        self,
        out: Path,
        store: MemoryStore,
        predictor: PredictorFactory,
        reflector: ReflectorFactory,
        *,
        experiment: str = "main",
        progress: Callable[[int], None] | None = None,
    ) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.store = store
        self.make_predictor = predictor
        self.make_reflector = reflector
        self.experiment = experiment
        self.progress = progress or (lambda n: None)
        self.records_path = self.out / "records.jsonl"
        self.done = self._load_done()

    def _load_done(self) -> dict[tuple[str, str, int, int], dict[str, Any]]:
        # Under the appenders' lock: a line another worker is writing is not a cut one.
        with self.records_path.open("ab") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                return load_records(self.records_path, repair=True)
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def _append(self, rec: dict[str, Any]) -> None:
        """One record, whole, even with other processes appending (``pam eval --jobs``)."""
        line = (json.dumps(rec) + "\n").encode()
        with self.records_path.open("ab") as fh:
            fcntl.flock(fh, fcntl.LOCK_EX)
            try:
                fh.write(line)
                fh.flush()
            finally:
                fcntl.flock(fh, fcntl.LOCK_UN)

    def _key(self, cond: Condition, seed: int, scenario: str) -> MemoryKey:
        return MemoryKey(
            user=f"eval-seed{seed}",
            name=f"{self.experiment}-{scenario}-{cond.name}".replace(">", "")[:128],
        )

    def _memory_for(self, key: MemoryKey, day: int) -> tuple[bool, Memory | None]:
        """The stored memory meant for ``day`` (found, memory)."""
        try:
            history = self.store.history(key)
        except NotFound:
            return False, None
        for info in reversed(history):
            if info.reason == f"memory for day {day}":
                return True, self.store.get(key, info.version).memory
        return False, None

    def _save(self, key: MemoryKey, memory: Memory, day: int) -> None:
        reason = f"memory for day {day}"
        try:
            latest = self.store.get(key)
        except NotFound:
            self.store.create(key, memory, author="reflector", reason=reason)
            return
        self.store.update(
            key, memory, expected_version=latest.info.version, author="reflector", reason=reason
        )

    def run_chain(
        self,
        cond: Condition,
        seed: int,
        training: Day | None,
        days: Sequence[Day] | DaySource,
        *,
        frames: bool = False,
    ) -> ChainResult:
        """Days 1..N of ``cond`` and ``seed``: a sequence of days is replayed (open loop);
        a ``DaySource`` such as ``ClosedDays`` lives each day with the predictor."""
        source = days if hasattr(days, "play") else ReplayedDays(days)
        scenario = source.scenario
        catalog = source.catalog
        key = self._key(cond, seed, scenario)
        result = ChainResult()
        reflector = self.make_reflector(cond.memory_kind, catalog) if cond.memory_kind else None
        # The memory for day 1: the transfer's source, or built from the training day.
        found, memory = self._memory_for(key, 1)
        build: Reflection | None = None
        if not found and cond.memory_kind:
            if cond.start is not None:
                memory = cond.start
            elif cond.build and training is not None and reflector is not None:
                # The training day's frames go with it (a VLM reflector watches them).
                build = reflector.reflect(training.observation(), None)
                memory = build.memory
            if memory is not None:
                self._save(key, memory, 1)
        previous = None
        for d in range(1, len(source) + 1):
            rec_key = (self.experiment, cond.name, seed, d)
            if d > 1:
                found, stored = self._memory_for(key, d)
                if found:
                    memory = stored
            if rec_key in self.done:
                result.records.append(self.done[rec_key])
                previous = memory
                self.progress(1)
                continue
            predictor = self.make_predictor(cond, catalog, memory)
            day, run = source.play(d, predictor, frames=frames)
            rec = {
                "experiment": self.experiment,
                "loop": "closed" if run.closed else "open",
                "scenario": scenario,
                "condition": cond.name,
                "label": cond.label,
                "day": d,
                "seed": seed,
                "variant": day.truth.annotation.get("variant"),
                **score(day, run),
                "ticks": len(run.times),  # the day's decisions (a gate calls the model on fewer)
                "model_calls": run.calls,
                **_tokens(predictor),
                "reflect_prompt_tokens": 0,
                "reflect_completion_tokens": 0,
                "errors": run.errors,
                # The day-1 build's error (the day then runs with no memory), and the night's.
                "build_error": None,
                "reflection_error": None,
                "reflection_failures": 0,
                "wall_s": run.wall_s,
                **_memory_size(memory),
                "memory": codec.to_dict(memory, include_meta=False) if memory is not None else None,
                "memory_diff": diff(previous, memory).to_dict() if memory is not None else None,
            }
            if d == 1 and build is not None:
                rec["build_error"] = build.error
                _add_reflection(rec, build)
            reflect_s = 0.0
            if reflector is not None and cond.evolving:
                seen = (
                    day.observation()  # the robot's real outcomes are in the day
                    if run.closed
                    else day.observation(robot=run.dispatches(day), replayed=True)
                )
                t0 = time.perf_counter()
                r = reflector.reflect(seen, memory)
                reflect_s = time.perf_counter() - t0
                rec["reflection_error"] = r.error
                _add_reflection(rec, r)
                if r.memory is not None:
                    self._save(key, r.memory, d + 1)
            elif cond.memory_kind and memory is not None:
                self._save(key, memory, d + 1)  # frozen: the same memory again
            rec["reflect_s"] = reflect_s
            self._append(rec)
            self.done[rec_key] = rec
            result.records.append(rec)
            previous = memory
            self.progress(1)
        found, last = self._memory_for(key, len(source) + 1)
        result.final_memory = last if found else memory
        return result


def load_records(
    path: Path, *, repair: bool = False
) -> dict[tuple[str, str, int, int], dict[str, Any]]:
    """The records of an earlier run, by (experiment, condition, seed, day); {} when none.

    A last line cut short (the run was killed mid-write) is left out, so that day runs
    again, and with ``repair`` cut from the file, so that appending stays clean. Any other
    bad line is a DataFileError naming the file and the line.
    """
    if not path.exists():
        return {}
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise DataFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    complete = data[: data.rfind(b"\n") + 1]
    if repair and len(complete) < len(data):
        with path.open("r+b") as fh:
            fh.truncate(len(complete))
    done = {}
    for n, raw in enumerate(complete.splitlines(), 1):
        text = datafile.decode(raw, path, line=n)
        if not text.strip():
            continue
        r = datafile.parse_json(text, path, line=n)
        try:
            done[(r["experiment"], r["condition"], r["seed"], r["day"])] = r
        except (KeyError, TypeError):
            raise DataFileError(path, "not a record of pam eval", line=n) from None
    return done
