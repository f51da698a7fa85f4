"""A lexical guard for cue matching: what sentence embeddings confuse, words can tell apart.

MiniLM embeddings put "Person opens the laptop" and "Person closes the laptop" closer
(cosine about 0.8) than "Person starts typing" and "Person begins working on the laptop"
(about 0.54): events of opposite polarity share almost every word. No threshold separates
them, so the trigger matcher checks three things a caption must not contradict in a cue:
- polarity: sitting vs standing up or leaving, arriving vs leaving, opening vs closing, starting vs stopping, taking vs
  putting down vs throwing away vs putting back;
- the object: when both name a desk object, the first one named must be the same;
- the actor: a cue about the person is not met by something the robot did.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

_GROUPS: dict[str, re.Pattern[str]] = {
    name: re.compile(pattern)
    for name, pattern in {
        "sit": r"\b(sits?|sitting|seated|takes? a seat|settles? into)\b",
        "stand": r"\b(stands? up|gets? up|rises?|standing up)\b",
        "arrive": r"\b(walks? (up )?(in)?to|arrives?|comes? to|enters?)\b",
        "leave": r"\b(leaves?|leaving|walks? away|exits?)\b",
        "open": r"\b(opens?|opening|flips? \w+( \w+)? open|lifts? the lid)\b",
        "close": r"\b(closes?|closing|shuts?|folds? \w+( \w+)? closed)\b",
        "start": r"\b(starts?|starting|begins?|beginning|digs? into)\b",
        "stop": r"\b(stops?|stopping|finish(es)?|finishing|finished|is done|done with|pauses?)\b",
        "take": r"\b(picks? up|grabs?|reach(es)? for|lifts? the (?!lid)\w+|takes? (?!a seat|a sip)(the|a|an)?)\b",
        "place": r"\b(places?|puts? \w+( \w+)? down|puts? down|sets? \w+( \w+)? down|sets? down)\b",
        "trash": r"\b(throws?|discards?|trash)\b",
        "store": r"\b(puts? \w+( \w+)? (back|away)|returns?|in storage|to the storage)\b",
    }.items()
}

_OPPOSED: frozenset[frozenset[str]] = frozenset(
    frozenset(p)
    for p in [
        ("sit", "stand"),
        ("sit", "leave"),
        ("arrive", "leave"),
        ("open", "close"),
        ("start", "stop"),
        ("take", "place"),
        ("take", "trash"),
        ("take", "store"),
        ("place", "trash"),
        ("place", "store"),
        ("trash", "store"),
    ]
)

# Desk objects and the words that name them; 'bottle' alone is ambiguous and left out.
_OBJECTS: dict[str, str] = {
    "cereal": "cereal",
    "milk": "milk",
    "bowl": "bowl",
    "spoon": "spoon",
    "laptop": "laptop",
    "keyboard": "laptop",
    "computer": "laptop",
    "wipe": "wipe",
    "wipes": "wipe",
    "coke": "coke",
    "can": "coke",
    "water": "water",
    "pill": "medicine",
    "pills": "medicine",
    "medicine": "medicine",
    "medication": "medicine",
}
_WORD = re.compile(r"[a-z]+")
_ROBOT = re.compile(r"\b(robot|the arm|gripper)\b")


@dataclass(frozen=True)
class CueProfile:
    """The words of a sentence that the guard compares."""

    groups: frozenset[str]
    first_object: str | None
    by_robot: bool


@lru_cache(maxsize=8192)
def profile(text: str) -> CueProfile:
    """What ``text`` says happens (polarity groups), to what (first object), and by whom."""
    low = text.lower()
    groups = frozenset(name for name, rx in _GROUPS.items() if rx.search(low))
    first = next((_OBJECTS[w] for w in _WORD.findall(low) if w in _OBJECTS), None)
    return CueProfile(groups=groups, first_object=first, by_robot=bool(_ROBOT.search(low)))


def conflict(cue: CueProfile, caption: CueProfile) -> str | None:
    """Why ``caption`` contradicts ``cue`` ('polarity', 'object', 'actor'), or None."""
    if caption.by_robot and not cue.by_robot:
        return "actor"
    if cue.first_object and caption.first_object and cue.first_object != caption.first_object:
        return "object"
    only_cue, only_caption = cue.groups - caption.groups, caption.groups - cue.groups
    if any(frozenset((a, b)) in _OPPOSED for a in only_cue for b in only_caption):
        return "polarity"
    return None
