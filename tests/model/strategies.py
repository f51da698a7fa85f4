"""Hypothesis strategies for valid memories."""

from hypothesis import strategies as st

from pam.memory import (
    LOCATIONS,
    FsmMemory,
    ListMemory,
    Provenance,
    Rule,
    RuleMeta,
    State,
    Transition,
)

_words = st.sampled_from(
    ["cereal", "milk", "bowl", "spoon", "laptop", "wet wipe", "desk", "Coke", "pill", "water"]
)
_verbs = st.sampled_from(["places", "pours", "finishes", "opens", "closes", "sits at", "holds"])
cue = st.builds(lambda v, w: f"Person {v} the {w}", _verbs, _words)
trigger = st.lists(cue, min_size=1, max_size=4).map(" or ".join)
action = st.builds(
    lambda w, loc: f"Pick up the {w} and place it {loc}.", _words, st.sampled_from(LOCATIONS)
)
signature = st.lists(
    st.sampled_from(["jug:hand>near_person", "jug:touch+", "hold:jug", "posture>seated"]),
    max_size=3,
    unique=True,
).map(lambda xs: tuple(sorted(xs)))
provenance = st.builds(
    lambda day, a, b, r, c, sig: Provenance(
        day=day,
        t_start_s=float(min(a, b)),
        t_end_s=float(max(a, b)),
        reflection=r,
        cue=c,
        signature=sig,
    ),
    st.integers(1, 30),
    st.integers(0, 300),
    st.integers(0, 300),
    st.sampled_from(["", "day2-fsm"]),
    st.sampled_from(["", "Person pours the jug"]),
    signature,
)
meta = st.builds(
    lambda p, f, u: RuleMeta(provenance=tuple(p), times_fired=f, times_undone=u),
    st.lists(provenance, max_size=2),
    st.integers(0, 50),
    st.integers(0, 50),
)
rule = st.builds(Rule, trigger=trigger, action=action, meta=st.none() | meta)
text = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=["Cs", "Cc"]), max_size=40)
state_id = st.from_regex(r"\A[a-z][a-z0-9]{0,6}(_[a-z0-9]{1,5}){0,2}\Z")


@st.composite
def fsm_memory(draw) -> FsmMemory:
    ids = draw(st.lists(state_id, min_size=1, max_size=5, unique=True))
    states = []
    for sid in ids:
        targets = draw(st.lists(st.sampled_from(ids), max_size=2, unique=True))
        states.append(
            State(
                id=sid,
                description=draw(text),
                rules=tuple(draw(st.lists(rule, max_size=3))),
                next=tuple(
                    Transition(to=t, on=draw(cue), meta=draw(st.none() | meta)) for t in targets
                ),
            )
        )
    return FsmMemory(initial_state=draw(st.sampled_from(ids)), states=tuple(states))


list_memory = st.builds(lambda rs: ListMemory(rules=tuple(rs)), st.lists(rule, max_size=6))
memory = fsm_memory() | list_memory
