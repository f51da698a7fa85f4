"""Checks a routine document against itself and builds the ``Routine`` (see routine.py).

The JSON schema has already checked types and shapes; here are the rules that relate
fields: object and step references, catalogue tasks and their rules, variants that insert,
move or remove steps, and the ``days`` list.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pam.memory.catalog import TaskCatalog, builtin_catalog
from pam.schema import SchemaIssue
from pam.sim.routine import (
    ACTION_KINDS,
    LOCATION_PLACE,
    OBJECT_KINDS,
    ROBOT_KINDS,
    AnnotationRule,
    EventMatch,
    ObjectSpec,
    Routine,
    RoutineError,
    Step,
    Variant,
    apply_variant,
    did_you_mean,
    match_task_object,
)


class RoutineValidator:
    """Cross-field checks of a schema-valid routine document, and construction of the Routine.

    Collects every problem (with its field path) before raising one RoutineError, and
    applies every variant once so that a bad variant fails at load time.
    """

    def __init__(self, data: Mapping[str, Any], source: str) -> None:
        self.data = data
        self.source = source
        self.issues: list[SchemaIssue] = []

    def fail(self, path: str, message: str) -> None:
        self.issues.append(SchemaIssue(path, message))

    def build(self) -> Routine:
        d = self.data
        catalog = self._catalog(d["catalog"])
        jitter = float(d.get("jitter", 0.1))
        objects = self._objects(d["objects"])
        names = {o.name for o in objects}
        steps: list[Step] = []
        for pi, phase in enumerate(d["phases"]):
            for si, raw in enumerate(phase["steps"]):
                path = f"phases[{pi}].steps[{si}]"
                steps.append(self._step(raw, phase["name"], jitter, names, path))
        seen: dict[str, str] = {}
        for pi, phase in enumerate(d["phases"]):
            for si, raw in enumerate(phase["steps"]):
                path = f"phases[{pi}].steps[{si}].id"
                if raw["id"] in seen:
                    self.fail(path, f"duplicate step id {raw['id']!r} (first at {seen[raw['id']]})")
                seen.setdefault(raw["id"], path)
        rules: dict[str, AnnotationRule] = {}
        if catalog is not None:
            for key, raw in d["annotations"].items():
                rule = self._rule(key, raw, catalog, objects, names, f"annotations.{key}")
                if rule:
                    rules[key] = rule
            for task in catalog:
                if task.id not in d["annotations"]:
                    self.fail(
                        f"annotations.{task.id}",
                        f"required: a rule for task {task.id} ({task.action})",
                    )
        variants = {}
        for key, raw in d["variants"].items():
            variants[key] = self._variant(key, raw, jitter, names, catalog, objects, steps)
        for i, day in enumerate(d["days"]):
            if day not in d["variants"]:
                self.fail(f"days[{i}]", f"no variant {day!r}{did_you_mean(day, d['variants'])}")
        if self.issues:
            raise RoutineError(self.source, self.issues)
        assert catalog is not None
        robot = d.get("robot", {})
        return Routine(
            name=d["name"],
            description=d.get("description", ""),
            source=self.source,
            catalog=catalog,
            tick_hz=float(d.get("tick_hz", 10)),
            robot_reach_s=float(robot.get("reach_s", 2.0)),
            robot_carry_s=float(robot.get("carry_s", 3.0)),
            objects=objects,
            steps=tuple(steps),
            rules=rules,
            variants=variants,
            days=tuple(d["days"]),
            raw=d,
        )

    def _catalog(self, raw: Any) -> TaskCatalog | None:
        try:
            if isinstance(raw, str):
                return builtin_catalog(raw)
            return TaskCatalog.from_dict(raw, source="catalog")
        except (KeyError, ValueError) as exc:
            self.fail("catalog", str(exc).strip("'\""))
            return None

    def _objects(self, raw: list[Mapping[str, Any]]) -> tuple[ObjectSpec, ...]:
        out = []
        seen = set()
        for i, o in enumerate(raw):
            if o["name"] in seen:
                self.fail(f"objects[{i}].name", f"duplicate object name {o['name']!r}")
            seen.add(o["name"])
            need = {"box": 3, "cylinder": 2, "sphere": 1, "laptop": 3}[o["shape"]]
            if len(o["size"]) != need:
                self.fail(
                    f"objects[{i}].size",
                    f"a {o['shape']} needs {need} size value(s), got {len(o['size'])}",
                )
            at = o.get("at")
            if at is not None and len(at) != 2:
                self.fail(f"objects[{i}].at", f"expected [x, y] on the desk, got {at}")
            out.append(
                ObjectSpec(
                    name=o["name"],
                    start=o["start"],
                    shape=o["shape"],
                    size=tuple(float(x) for x in o["size"]),
                    color=tuple(float(x) for x in o["color"][:3]),  # type: ignore[arg-type]
                    state=o.get("state", ""),
                    at=(float(at[0]), float(at[1])) if at and len(at) == 2 else None,
                    aliases=tuple(o.get("aliases", ())),
                )
            )
        return tuple(out)

    def _step(
        self, raw: Mapping[str, Any], phase: str, jitter: float, names: set[str], path: str
    ) -> Step:
        do = raw["do"]
        if do in OBJECT_KINDS and "object" not in raw:
            self.fail(f"{path}.object", f"required: a '{do}' step needs an object")
        if do == "pour" and "target" not in raw:
            self.fail(
                f"{path}.target", "required: a 'pour' step needs a target (what it is poured into)"
            )
        for key in ("object", "target"):
            if key in raw and raw[key] not in names:
                self.fail(f"{path}.{key}", f"no object {raw[key]!r}{did_you_mean(raw[key], names)}")
        for i, c in enumerate(raw.get("carrying", ())):
            if c not in names:
                self.fail(f"{path}.carrying[{i}]", f"no object {c!r}{did_you_mean(c, names)}")
        for key in raw.get("sets", {}):
            if key not in names:
                self.fail(f"{path}.sets.{key}", f"no object {key!r}{did_you_mean(key, names)}")
        return Step(
            id=raw["id"],
            do=do,
            phase=phase,
            duration=float(raw["duration"]),
            jitter=float(raw.get("jitter", jitter)),
            object=raw.get("object"),
            target=raw.get("target"),
            carrying=tuple(raw.get("carrying", ())),
            sets=tuple(sorted(raw.get("sets", {}).items())),
            ends_in=raw.get("ends_in"),
            activity=raw.get("activity"),
        )

    def _event(
        self, raw: Mapping[str, Any], names: set[str], path: str, default_at: str = "end"
    ) -> EventMatch:
        kinds = ACTION_KINDS | ROBOT_KINDS
        if raw["kind"] not in kinds:
            self.fail(
                f"{path}.kind",
                f"unknown action kind {raw['kind']!r}{did_you_mean(raw['kind'], kinds)}",
            )
        if "object" in raw and raw["object"] not in names:
            self.fail(
                f"{path}.object",
                f"no object {raw['object']!r}{did_you_mean(raw['object'], names)}",
            )
        return EventMatch(
            kind=raw["kind"],
            object=raw.get("object"),
            actor=raw.get("actor", "robot" if raw["kind"] in ROBOT_KINDS else "person"),
            at=raw.get("at", default_at),
            state=raw.get("state"),
        )

    def _rule(
        self,
        key: str,
        raw: Mapping[str, Any],
        catalog: TaskCatalog,
        objects: tuple[ObjectSpec, ...],
        names: set[str],
        path: str,
    ) -> AnnotationRule | None:
        ids = [t.id for t in catalog]
        if key not in ids:
            self.fail(
                path, f"no task {key!r} in catalogue {catalog.name!r}{did_you_mean(key, ids)}"
            )
            return None
        task = catalog[catalog.by_id(key)]
        obj = match_task_object(task, objects)
        if obj is None:
            self.fail(
                path,
                f"task {key} moves {task.parsed.object!r}, which no object of the routine is named or aliased as",
            )
            return None
        start = self._event(raw["from"], names, f"{path}.from")
        until = (
            self._event(raw["until"], names, f"{path}.until", default_at="start")
            if "until" in raw
            else None
        )
        occurrence = raw.get("occurrence")
        if raw.get("once") and occurrence not in (None, 1):
            self.fail(f"{path}.occurrence", "once: true means occurrence 1; give one of them")
        return AnnotationRule(
            key,
            obj,
            LOCATION_PLACE[task.location],
            start,
            until,
            bool(raw.get("once")),
            occurrence,
        )

    def _variant(
        self,
        key: str,
        raw: Mapping[str, Any],
        jitter: float,
        names: set[str],
        catalog: TaskCatalog | None,
        objects: tuple[ObjectSpec, ...],
        steps: list[Step],
    ) -> Variant:
        path = f"variants.{key}"
        inserted = []
        for i, item in enumerate(raw.get("insert", ())):
            step = self._step(item["step"], "", jitter, names, f"{path}.insert[{i}].step")
            anchors = [k for k in ("after", "before") if k in item]
            if len(anchors) != 1:
                self.fail(f"{path}.insert[{i}]", "expected exactly one of 'after' or 'before'")
                continue
            inserted.append((item.get("after"), item.get("before"), step))
        moves = []
        for i, item in enumerate(raw.get("move", ())):
            if len([k for k in ("after", "before") if k in item]) != 1:
                self.fail(f"{path}.move[{i}]", "expected exactly one of 'after' or 'before'")
                continue
            moves.append((item["step"], item.get("after"), item.get("before")))
        for k, place in raw.get("desk", {}).items():
            if k not in names:
                self.fail(f"{path}.desk.{k}", f"no object {k!r}{did_you_mean(k, names)}")
            elif place == "hand":
                pass
        task_objects = set()
        if catalog is not None:
            task_objects = {o for t in catalog if (o := match_task_object(t, objects))}
        for old, new in raw.get("swap", {}).items():
            for name, where in ((old, "key"), (new, "value")):
                if name not in names:
                    self.fail(
                        f"{path}.swap.{old}",
                        f"no object {name!r} ({where}){did_you_mean(name, names)}",
                    )
            if old in task_objects:
                self.fail(
                    f"{path}.swap.{old}",
                    f"{old!r} is moved by a catalogue task and cannot be swapped",
                )
        rules = {}
        if catalog is not None:
            for tid, rr in raw.get("annotations", {}).items():
                rule = self._rule(tid, rr, catalog, objects, names, f"{path}.annotations.{tid}")
                if rule:
                    rules[tid] = rule
        variant = Variant(
            name=key,
            description=raw.get("description", ""),
            routine_change=bool(raw.get("routine_change", False)),
            timing_scale=float(raw.get("timing_scale", 1.0)),
            durations=dict(raw.get("durations", {})),
            desk=dict(raw.get("desk", {})),
            remove=tuple(raw.get("remove", ())),
            insert=tuple(inserted),
            move=tuple(moves),
            swap=dict(raw.get("swap", {})),
            annotations=rules,
        )
        ids = {s.id for s in steps}
        for i, sid in enumerate(variant.remove):
            if sid not in ids:
                self.fail(f"{path}.remove[{i}]", f"no step {sid!r}{did_you_mean(sid, ids)}")
        try:
            applied = apply_variant(tuple(steps), variant)
        except KeyError as exc:
            self.fail(
                path, f"insert/move refers to a step that does not exist at that point: {exc}"
            )
            return variant
        applied_ids = {s.id for s in applied}
        if len(applied_ids) != len(applied):
            self.fail(f"{path}.insert", "an inserted step reuses an existing step id")
        for sid in variant.durations:
            if sid not in applied_ids:
                self.fail(
                    f"{path}.durations.{sid}",
                    f"no step {sid!r} on this day{did_you_mean(sid, applied_ids)}",
                )
        return variant
