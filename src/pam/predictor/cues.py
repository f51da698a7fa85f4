"""A lexical guard for cue matching: what sentence embeddings confuse, structure can tell apart.

Sentence embeddings put an event and its opposite ("opens" / "closes" the same thing,
"starts" / "stops" the same activity) about as close as two wordings of one event, so no
similarity threshold separates them. Before a caption may satisfy a memory cue, the guard
compares three things it can read off both:

- **polarity**: which of a few generic event classes a sentence says happens (sitting
  down / standing up, arriving / leaving, opening / closing, starting / stopping, taking /
  setting down / putting back / throwing away); two descriptions of one event share a
  family of classes (``FAMILY``). The classes are read from general English verbs
  (``LEXICON``), never from any routine's or caption bank's wording;
- **objects**: which known objects it names. The vocabulary is the task catalogue's
  objects and their aliases plus whatever names perception reports (``Vocabulary``);
- **actor**: whether the robot did it.

A structured event (one with ``kind``, ``actor`` and ``objects``) is read from those fields:
its kind is read as words by the same lexicon ("<verb>_start" is a start). A caption
without them (a plain captioner's) is read as language.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterable
from dataclasses import dataclass

from pam.memory.action import normalize_object
from pam.memory.catalog import TaskCatalog
from pam.perception import SceneEvent

# Generic event classes and the English words that signal them. Written from general
# usage (common verbs, their inflections and phrasal forms), not from any caption bank.
_T = r"(?:the|a|an|his|her|their|its|some|that|this)"
LEXICON: dict[str, str] = {
    "sit": r"\b(sits?|sitting|sat|seated|seats? (?:him|her|them)sel(?:f|ves)|takes? a seat|taking a seat|took a seat|be seated)\b",
    "stand": r"\b(stands?|standing|stood|gets? up|getting up|got up|rises?|rising|rose)\b",
    "arrive": r"\b(arrives?|arriving|arrived|enters?|entering|entered|comes? (?:in|over|up|to)|coming (?:in|over|up|to)|came (?:in|over|up|to)|approach(?:es|ing|ed)?|walks? (?:in|up|over)|walking (?:in|up|over)|walked (?:in|up|over)|steps? up|shows? up)\b",
    "leave": rf"\b(leaves?(?! (?:{_T}\s)?(?:\w+\s){{0,3}}(?:on|in|beside|next to|by|lying|behind))|leaving|exits?|exiting|exited|departs?|departing|departed|walks? (?:away|off|out)|walking (?:away|off|out)|walked (?:away|off|out)|goes (?:away|off)|went (?:away|off)|heads? (?:off|out|away)|steps? away|moves? away)\b",
    "open": r"\b(opens?|opening|opened|unfolds?|unfolding|unfolded|uncaps?|unscrews?|unwraps?)\b",
    "close": r"\b(closes?|closing|closed|shuts?|shutting|folds? \w+(?: \w+)? (?:shut|closed|down)|screws? \w+ (?:shut|closed))\b",
    "start": r"\b(starts?|starting|started|begins?|beginning|began|begun|commenc(?:es?|ing|ed)|sets? about|gets? going|resumes?|resuming|resumed)\b",
    "stop": r"\b(stops?|stopping|stopped|finish(?:es|ed|ing)?|ends?|ending|ended|completes?|completing|completed|is done|are done|was done|done with|pauses?|pausing|paused|ceases?|quits?|halts?|wraps? up|is through)\b",
    "take": rf"\b(picks? up|picking up|picked up|grabs?|grabbing|grabbed|takes? (?!a seat|a sip|a bite|a break|a look|a moment)(?:{_T}\s)?\w|took (?!a seat|a sip|a bite)|reach(?:es|ing|ed)? for|lifts? (?!the lid)|fetch(?:es|ing|ed)?|retriev(?:es?|ing|ed)|collects?|seiz(?:es?|ing|ed)|snatch(?:es|ing|ed)?)\b",
    "place": rf"\b(places?|placing|placed|lowers?|lowering|lowered|brings? (?:{_T}\s)?(?:\w+\s){{0,2}}down|bringing (?:{_T}\s)?(?:\w+\s){{0,2}}down|brought (?:{_T}\s)?(?:\w+\s){{0,2}}down|puts? (?:{_T}\s)?(?:\w+\s){{0,2}}down|putting (?:{_T}\s)?(?:\w+\s){{0,2}}down|sets? (?:{_T}\s)?(?:\w+\s){{0,2}}(?:down|aside)|setting (?:{_T}\s)?(?:\w+\s){{0,2}}(?:down|aside)|lays?|laying|laid|rests? (?:{_T}\s)?\w+ on|deposits?|pushes (?:{_T}\s)?(?:\w+\s){{0,2}}aside|leaves? (?:{_T}\s)?(?:\w+\s){{0,3}}(?:on|in|beside|next to|by|lying|behind))\b",
    "trash": r"\b(throws?|throwing|threw|thrown|toss(?:es|ing|ed)?|discards?|discarding|discarded|dispos(?:es?|ing|ed) of|bins?|binned|trash(?:es|ed)?|garbage|rubbish|waste (?:bin|basket))\b",
    "store": rf"\b(puts? (?:{_T}\s)?(?:\w+\s){{0,2}}(?:back|away)|putting (?:{_T}\s)?(?:\w+\s){{0,2}}(?:back|away)|returns?|returning|returned|stows?|stowing|stowed|(?:back|away) (?:in|into|on|to) (?:the )?(?:storage|shelf|cupboard|cabinet|corner)|in(?:to)? (?:the )?storage|to (?:the )?storage)\b",
}
_GROUPS: dict[str, re.Pattern[str]] = {k: re.compile(v) for k, v in LEXICON.items()}

# Classes that can describe one and the same event: going (standing up, leaving), letting
# go (finishing an activity, setting a thing down). Two descriptions whose classes fall in
# no common family describe different events: arriving at the desk is not sitting down at
# it (the person may stand a while first; "walks up to the desk" matched a cue of sitting).
FAMILY: dict[str, str] = {
    "arrive": "arrive",
    "sit": "sit",
    "stand": "go",
    "leave": "go",
    "stop": "release",
    "place": "release",
    "start": "begin",
    "take": "take",
    "open": "open",
    "close": "close",
    "store": "store",
    "trash": "trash",
}
# What the robot is called in a caption (a generic word list, not a caption template).
_ROBOT = re.compile(r"\b(robot|robotic|the arm|gripper|manipulator)\b")
_WORD = re.compile(r"[a-z0-9]+")
_SUFFIX = {"start": "starts", "end": "finishes", "begin": "begins", "stop": "stops"}


def kind_words(kind: str) -> str:
    """A structured event kind read as words: 'pour_end' -> 'pour finishes', 'sit_down' -> 'sit down'."""
    words = kind.lower().replace("-", "_").split("_")
    if len(words) > 1 and words[-1] in _SUFFIX:
        words[-1] = _SUFFIX[words[-1]]
    return " ".join(w for w in words if w)


def _stem(word: str) -> str:
    """A crude plural fold, so 'pots' and 'pot' are one name."""
    if len(word) > 3 and word.endswith("es") and word[-3] in "sxz":
        return word[:-2]
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        return word[:-1]
    return word


class Vocabulary:
    """The object names System 2 knows, each mapped to one key per object.

    Seeded from the task catalogue (every task's object and its aliases share the key of the
    task's object); names perception reports are added as they are seen (``add``). Thread
    safe; ``version`` changes whenever a name is added, so cached profiles can be renewed.
    """

    def __init__(self, catalog: TaskCatalog | None = None, names: Iterable[str] = ()) -> None:
        self._lock = threading.Lock()
        self._phrases: dict[tuple[str, ...], str] = {}
        self.version = 0
        if catalog is not None:
            for task in catalog:
                key = task.object
                for name in (key, *task.aliases):
                    self._put(name, key)
        self.add(names)

    def _put(self, name: str, key: str) -> bool:
        words = tuple(_stem(w) for w in normalize_object(name).split())
        if not words or words in self._phrases:
            return False
        self._phrases[words] = key
        return True

    def add(self, names: Iterable[str]) -> None:
        """Learn names perception reports ('paper_cup' is the phrase 'paper cup')."""
        with self._lock:
            changed = False
            for name in names:
                if not name:
                    continue
                words = tuple(_stem(w) for w in normalize_object(name.replace("_", " ")).split())
                if words and words not in self._phrases:
                    self._phrases[words] = " ".join(words)
                    changed = True
            if changed:
                self.version += 1

    def key(self, name: str) -> str:
        """The key of a reported name (its own normalised form when unknown)."""
        words = tuple(_stem(w) for w in normalize_object(name.replace("_", " ")).split())
        with self._lock:
            return self._phrases.get(words, " ".join(words))

    def objects_in(self, text: str) -> tuple[str, ...]:
        """The keys of the objects ``text`` names, in order of first mention (longest names win)."""
        words = [_stem(w) for w in _WORD.findall(text.lower())]
        with self._lock:
            phrases = sorted(self._phrases.items(), key=lambda kv: -len(kv[0]))
        found: list[tuple[int, str]] = []
        used = [False] * len(words)
        for phrase, key in phrases:
            n = len(phrase)
            for i in range(len(words) - n + 1):
                if tuple(words[i : i + n]) == phrase and not any(used[i : i + n]):
                    found.append((i, key))
                    for j in range(i, i + n):
                        used[j] = True
        out: list[str] = []
        for _, key in sorted(found):
            if key not in out:
                out.append(key)
        return tuple(out)


@dataclass(frozen=True)
class CueProfile:
    """What a sentence or an event says happens (polarity classes), to what, and by whom."""

    groups: frozenset[str]
    objects: tuple[str, ...]  # object keys, main object first
    by_robot: bool

    @property
    def first_object(self) -> str | None:
        return self.objects[0] if self.objects else None


def groups_of(text: str) -> frozenset[str]:
    low = text.lower()
    return frozenset(name for name, rx in _GROUPS.items() if rx.search(low))


def profile_text(text: str, vocab: Vocabulary) -> CueProfile:
    """The profile of a natural-language cue or caption."""
    return CueProfile(
        groups=groups_of(text),
        objects=vocab.objects_in(text),
        by_robot=bool(_ROBOT.search(text.lower())),
    )


def profile_event(event: SceneEvent, vocab: Vocabulary) -> CueProfile:
    """The profile of a perceived event: its structured fields where perception gave them
    (the classes its kind names join those its words name; its objects and actor replace
    what the words say)."""
    text = profile_text(event.caption, vocab)
    groups = groups_of(kind_words(event.kind)) if event.kind else frozenset()
    objects = tuple(dict.fromkeys(vocab.key(o) for o in event.objects)) or text.objects
    by_robot = event.actor == "robot" if event.actor else text.by_robot
    return CueProfile(groups=groups | text.groups, objects=objects, by_robot=by_robot)


def conflict(cue: CueProfile, caption: CueProfile) -> str | None:
    """Why ``caption`` contradicts ``cue`` ('actor', 'object', 'polarity'), or None.

    Polarity: both say what kind of event it is, and no family of ``FAMILY`` holds both.
    A side whose words name no class contradicts nothing (the embedding decides)."""
    if caption.by_robot != cue.by_robot:
        return "actor"
    if cue.objects and caption.objects and cue.objects[0] != caption.objects[0]:
        return "object"
    families = {FAMILY[g] for g in cue.groups}, {FAMILY[g] for g in caption.groups}
    if all(families) and not families[0] & families[1]:
        return "polarity"
    return None
