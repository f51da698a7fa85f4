"""Whatever a robot does, and whenever, the day ends and its logs stay consistent."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pam.sim.annotation import NO_ACT
from pam.sim.desk import DeskSim
from pam.sim.robot import DESTINATIONS
from pam.sim.routine import Routine

_REQUEST = st.tuples(
    st.floats(0, 300),
    st.one_of(st.integers(0, 5), st.tuples(st.integers(0, 8), st.sampled_from(DESTINATIONS))),
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    requests=st.lists(_REQUEST, max_size=8),
    scenario=st.sampled_from(["routine_a", "routine_b"]),
    seed=st.integers(0, 3),
)
def test_random_robot_interventions(requests, scenario, seed, request) -> None:
    routine: Routine = request.getfixturevalue(scenario)
    sim = DeskSim(routine, routine.day_variant(seed + 1), seed, record_states=False)
    pending = sorted(requests, key=lambda r: r[0])
    names = [o.name for o in routine.objects]
    while not sim.done:
        sim.step()
        while pending and sim.time >= pending[0][0]:
            _, what = pending.pop(0)
            held = set(sim.world.person.holding) | sim.world.person.touching
            if isinstance(what, int):
                obj = routine.task_object(routine.catalog[what])
                reply = sim.perform(what)
            else:
                obj, dest = names[what[0] % len(names)], what[1]
                reply = sim.pick_place(obj, dest)
            if obj in held:
                assert not reply.accepted
        assert sim.time < 3600
    res = sim.result()
    robot = [a for a in res.actions if a.actor == "robot"]
    assert all(a.result in ("done", "refused") for a in robot)
    assert all(a.reason for a in robot if a.result == "refused")
    # Labels agree with the occurrences, and no window outlives the person's presence.
    for i, label in enumerate(res.labels):
        open_ids = {
            o.task_id for o in res.occurrences if o.appropriate_from <= i < o.appropriate_until
        }
        assert (label == NO_ACT) == (not open_ids) and (label == NO_ACT or label in open_ids)
    assert sim.world.person.posture == "absent"
