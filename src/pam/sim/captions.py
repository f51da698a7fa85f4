"""Caption banks: how the simulated perception module words each event (``pam.captions/v1``).

A bank is a YAML file (``src/pam/data/captions/default.yaml`` is the shipped one; the format
is in docs/routines.md): for every event kind the simulator emits, a few templates, and one
is drawn per event from a seeded generator, so no consumer can rely on exact strings. A
test or a user swaps the whole wording by giving another bank (``--captions FILE``).
``load_caption_bank`` checks a file completely and raises ``CaptionBankError`` naming the
file and the field of every problem.
"""

from __future__ import annotations

import random
import string
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from pam import datafile
from pam.datafile import DataFileError
from pam.schema import SchemaIssue

CAPTIONS_DIR = Path(__file__).resolve().parent.parent / "data" / "captions"
CAPTIONS_FORMAT = "pam.captions/v1"

# Every event kind the simulator reports, and the placeholders a template may use.
PERSON_KINDS: tuple[str, ...] = (
    "enter", "leave", "sit_down", "stand_up", "place", "fetch_from_storage", "take",
    "pour_start", "pour_end", "eat_start", "eat_end", "drink_start", "drink_end",
    "use_start", "use_end", "take_pill", "wipe_start", "wipe_end", "type_start", "type_end",
    "open", "close", "set_aside", "put_back", "throw_away",
)  # fmt: skip
ROBOT_KINDS: tuple[str, ...] = ("robot_pick", "robot_place", "robot_refused")
KINDS: tuple[str, ...] = PERSON_KINDS + ROBOT_KINDS
PLACEHOLDERS = frozenset({"o", "t", "dest", "carrying"})
DESTINATIONS = ("near_person", "storage", "trash", "desk")
# Kinds reported at their start and at their end; every other kind is reported once.
DURATIVE = frozenset({"pour", "eat", "drink", "use", "wipe", "type"})
# Kinds reported when they begin (the rest when they are done).
AT_START = frozenset({"enter", "leave"})


class CaptionBankError(DataFileError):
    """A caption bank that cannot be used; ``issues`` holds every problem found."""

    def __init__(self, source: str, issues: list[SchemaIssue]) -> None:
        self.source = source
        self.issues = issues
        lines = "\n".join(f"  {i}" for i in issues)
        super().__init__(source, f"invalid caption bank ({len(issues)} problem(s)):\n{lines}")


def display_name(name: str) -> str:
    """The object as a caption names it: 'wet_wipe' -> 'wet wipe'."""
    return name.replace("_", " ")


@dataclass(frozen=True)
class CaptionBank:
    name: str
    templates: dict[str, tuple[str, ...]]
    carrying: str  # the 'enter' suffix, with {objects}
    destinations: dict[str, str]
    alias_rate: float = 0.0  # how often an object is named by one of its aliases
    source: str = ""


def _fields(template: str) -> set[str]:
    """The placeholders of a template; ValueError for a malformed one, or one with a format
    spec or conversion (``{o:>999999999}`` would make a caption of a gigabyte)."""
    fields = set()
    for _, name, spec, conversion in string.Formatter().parse(template):
        if name is None:
            continue
        if spec or conversion:
            raise ValueError(f"placeholder {{{name}}} takes no format spec or conversion")
        fields.add(name)
    return fields


def parse_caption_bank(data: Any, *, source: str = "<captions>") -> CaptionBank:
    """A bank from parsed YAML; CaptionBankError lists every problem."""
    issues: list[SchemaIssue] = []
    if not isinstance(data, dict):
        raise CaptionBankError(source, [SchemaIssue("", "expected a mapping")])
    if data.get("format") != CAPTIONS_FORMAT:
        issues.append(
            SchemaIssue("format", f"expected {CAPTIONS_FORMAT!r}, got {data.get('format')!r}")
        )
    kinds = data.get("kinds")
    templates: dict[str, tuple[str, ...]] = {}
    if not isinstance(kinds, dict):
        issues.append(SchemaIssue("kinds", "expected a mapping of event kind -> templates"))
        kinds = {}
    for kind in kinds:
        if kind not in KINDS:
            issues.append(
                SchemaIssue(f"kinds.{kind}", f"unknown event kind; expected one of {list(KINDS)}")
            )
    for kind in KINDS:
        value = kinds.get(kind)
        path = f"kinds.{kind}"
        if value is None:
            issues.append(SchemaIssue(path, "required: at least one template"))
            continue
        if (
            not isinstance(value, list)
            or not value
            or not all(isinstance(t, str) and t.strip() for t in value)
        ):
            issues.append(SchemaIssue(path, "expected a non-empty list of non-empty strings"))
            continue
        for i, t in enumerate(value):
            try:
                bad = _fields(t) - PLACEHOLDERS
            except ValueError as exc:
                issues.append(SchemaIssue(f"{path}[{i}]", f"not a valid template ({exc})"))
                continue
            if bad:
                issues.append(
                    SchemaIssue(
                        f"{path}[{i}]",
                        f"unknown placeholder(s) {sorted(bad)}; allowed: {sorted(PLACEHOLDERS)}",
                    )
                )
        templates[kind] = tuple(value)
    carrying = data.get("carrying", " carrying {objects}")
    if not isinstance(carrying, str) or "{objects}" not in carrying:
        issues.append(SchemaIssue("carrying", "expected a string containing {objects}"))
    dests = data.get("destinations")
    if (
        not isinstance(dests, dict)
        or set(dests) != set(DESTINATIONS)
        or not all(isinstance(v, str) for v in dests.values())
    ):
        issues.append(
            SchemaIssue(
                "destinations", f"expected a mapping with exactly {list(DESTINATIONS)} -> words"
            )
        )
        dests = {}
    rate = data.get("alias_rate", 0.0)
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0.0 <= rate <= 1.0:
        issues.append(SchemaIssue("alias_rate", f"expected a number in [0, 1], got {rate!r}"))
    if issues:
        raise CaptionBankError(source, issues)
    return CaptionBank(
        name=str(data.get("name") or Path(source).stem),
        templates=templates,
        carrying=carrying,
        destinations=dict(dests),
        alias_rate=float(rate),
        source=source,
    )


def shipped_caption_banks() -> list[str]:
    return sorted(p.stem for p in CAPTIONS_DIR.glob("*.yaml"))


@lru_cache(maxsize=16)
def load_caption_bank(name_or_path: str | Path = "default") -> CaptionBank:
    """A shipped bank by name ('default') or a bank file; CaptionBankError when invalid."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = CAPTIONS_DIR / f"{name_or_path}.yaml"
        if not path.exists():
            known = ", ".join(shipped_caption_banks())
            raise CaptionBankError(
                str(name_or_path),
                [SchemaIssue("", f"no such file or shipped bank (shipped: {known})")],
            )
    try:
        data = datafile.parse_yaml(datafile.read_text(path), str(path))
    except DataFileError as exc:
        raise CaptionBankError(str(path), [exc.as_issue()]) from None
    return parse_caption_bank(data, source=str(path))


class Captioner:
    """Words events from a caption bank with its own seeded generator."""

    def __init__(
        self,
        seed: str,
        bank: CaptionBank | None = None,
        aliases: dict[str, tuple[str, ...]] | None = None,
    ) -> None:
        self.rng = random.Random(f"{seed}:captions")
        self.bank = bank or load_caption_bank("default")
        self.aliases = aliases or {}

    def _name(self, obj: str) -> str:
        names = self.aliases.get(obj, ())
        if names and self.bank.alias_rate and self.rng.random() < self.bank.alias_rate:
            return self.rng.choice(names)
        return display_name(obj)

    def caption(
        self, kind: str, objects: tuple[str, ...], dest: str = "", carrying: tuple[str, ...] = ()
    ) -> str:
        template = self.rng.choice(self.bank.templates[kind])
        names = [self._name(o) for o in objects]
        carried = ""
        if carrying:
            listed = " and ".join(f"the {self._name(c)}" for c in carrying)
            carried = self.bank.carrying.format(objects=listed)
        return template.format(
            o=names[0] if names else "object",
            t=names[1] if len(names) > 1 else "table",
            dest=self.bank.destinations.get(dest, dest),
            carrying=carried,
        )
