"""The person: seeded, and closed loop (skips what the robot did, undoes what it should not)."""

from __future__ import annotations

from collections.abc import Callable

from pam.day.truth import ActionRecord
from pam.sim.desk import DeskSim
from pam.sim.routine import Routine


def _play(
    routine: Routine,
    seed: int,
    robot: Callable[[DeskSim], None] | None = None,
    variant: str = "day1",
) -> DeskSim:
    sim = DeskSim(routine, variant, seed)
    while not sim.done:
        sim.step()
        if robot is not None:
            robot(sim)
    return sim


def _person(sim: DeskSim, kind: str, obj: str) -> list[ActionRecord]:
    return [a for a in sim.actions if a.actor == "person" and a.kind == kind and obj in a.objects]


class _Script:
    """A scripted fake robot: each rule fires once, when its condition first holds."""

    def __init__(
        self, *rules: tuple[str, Callable[[DeskSim], bool], Callable[[DeskSim], object]]
    ) -> None:
        self.rules = list(rules)
        self.replies: dict[str, object] = {}

    def __call__(self, sim: DeskSim) -> None:
        for name, when, act in list(self.rules):
            if name not in self.replies and not sim.arm.busy and when(sim):
                self.replies[name] = act(sim)


def test_same_seed_same_day_and_different_seed_different_day(routine_a: Routine) -> None:
    a, b, c = _play(routine_a, 5), _play(routine_a, 5), _play(routine_a, 6)
    assert [x.to_json() for x in a.actions] == [x.to_json() for x in b.actions]
    assert a.states == b.states and a.true_events == b.true_events
    assert [x.to_json() for x in a.actions] != [x.to_json() for x in c.actions]


def test_robot_brings_cereal_early_so_the_person_skips_fetching_it(routine_a: Routine) -> None:
    seated = lambda s: s.world.person.posture == "seated"  # noqa: E731
    script = _Script(("T1", seated, lambda s: s.perform("T1")))
    sim = _play(routine_a, 1, script)
    assert script.replies["T1"].accepted
    assert not _person(sim, "fetch_from_storage", "cereal")
    skip = [a for a in sim.actions if a.kind == "skip" and a.step == "fetch_cereal"]
    assert len(skip) == 1 and "already on the desk" in skip[0].reaction
    robot_done = next(a for a in sim.actions if a.actor == "robot" and a.result == "done")
    pour = _person(sim, "pour", "cereal")[0]
    assert robot_done.t_end <= skip[0].t_start <= pour.t_start
    # The T1 window closes when the robot delivers, and nobody "did it" as the person.
    occ = next(o for o in sim.result().occurrences if o.task_id == "T1")
    assert (
        occ.done_by == "robot"
        and occ.appropriate_until == robot_done.t_end
        and occ.person_done is None
    )


def test_robot_removes_milk_before_pouring_so_the_person_fetches_it_back(
    routine_a: Routine,
) -> None:
    def poured_cereal(s: DeskSim) -> bool:
        return bool(_person(s, "pour", "cereal"))

    def milk_on_desk(s: DeskSim) -> bool:
        return s.world.place_of("milk") == "near_person" and "deliver" in script.replies

    script = _Script(
        ("deliver", poured_cereal, lambda s: s.perform("T2")),
        ("remove", milk_on_desk, lambda s: s.pick_place("milk", "storage")),
    )
    sim = _play(routine_a, 2, script)
    removed = [
        a
        for a in sim.actions
        if a.actor == "robot" and a.destination == "storage" and a.result == "done"
    ]
    assert removed, "the robot took the milk away"
    fetches = [
        a for a in _person(sim, "fetch_from_storage", "milk") if a.t_start >= removed[0].t_end
    ]
    pour = _person(sim, "pour", "milk")[0]
    assert fetches and fetches[0].t_end <= pour.t_start, (
        "the person fetched the milk back before pouring"
    )


def test_robot_takes_the_bowl_still_needed_so_the_person_fetches_it_back(
    routine_a: Routine,
) -> None:
    seated = lambda s: s.world.person.posture == "seated"  # noqa: E731
    script = _Script(("steal", seated, lambda s: s.pick_place("bowl", "storage")))
    sim = _play(routine_a, 3, script)
    back = _person(sim, "fetch_from_storage", "bowl")
    assert len(back) == 1 and "still needed" in back[0].reaction
    assert back[0].t_end <= _person(sim, "pour", "cereal")[0].t_start


def test_robot_brings_what_is_not_needed_so_the_person_puts_it_back(routine_a: Routine) -> None:
    script = _Script(
        ("medicine", lambda s: s.time > 60, lambda s: s.pick_place("medicine", "near_person"))
    )
    sim = _play(routine_a, 4, script)
    undo = _person(sim, "put_back", "medicine")
    assert len(undo) == 1 and "not needed" in undo[0].reaction
    assert sim.world.place_of("medicine") == "storage"


def test_robot_cannot_take_what_the_person_holds_or_touches(routine_a: Routine) -> None:
    replies = {}

    def robot(s: DeskSim) -> None:
        if "held" not in replies and "bowl" in s.world.person.holding:
            replies["held"] = s.pick_place("bowl", "storage")
        if "touched" not in replies and s.world.person.activity == "typing":
            replies["touched"] = s.pick_place("laptop", "storage")

    sim = _play(routine_a, 5, robot)
    assert not replies["held"].accepted and "holding the bowl" in replies["held"].reason
    assert not replies["touched"].accepted and "touching the laptop" in replies["touched"].reason
    refused = [a for a in sim.actions if a.actor == "robot" and a.result == "refused"]
    assert len(refused) == 2
    assert [e.kind for e in sim.true_events].count("robot_refused") == 2


def test_grasp_is_refused_when_the_person_picks_the_object_up_meanwhile(routine_a: Routine) -> None:
    """Accepted one second before the person fetches the milk; the gripper arrives too late."""
    sim = DeskSim(routine_a, "day1", 0)
    reply = None
    while not sim.done:
        sim.step()
        cur = sim.person.current
        if (
            reply is None
            and cur
            and cur.step.id == "before_milk"
            and cur.end_tick - sim.world.tick == 10
        ):
            reply = sim.pick_place("milk", "near_person")
    assert reply is not None and reply.accepted
    refused = [a for a in sim.actions if a.actor == "robot" and a.result == "refused"]
    assert len(refused) == 1 and "holding the milk" in refused[0].reason
    assert sim.world.place_of("milk") == "storage"


def _hover_during_fetch(routine: Routine, where: Callable[[DeskSim, float], tuple]) -> tuple:
    """Day 1 with the robot's hand at ``where`` (given the seconds since the cereal's fetch
    would have begun) until 3 s after that; the day's waits and the fetch, and the hover's
    end."""
    sim = DeskSim(routine, "day1", 1)
    hover_until = None
    while not sim.done:
        step = sim.person.queue[0][0].step if sim.person.queue else None
        current = sim.person.current
        if hover_until is None and step is not None and step.id == "fetch_cereal" and current:
            hover_until = current.end_tick / sim.world.tick_hz + 3.0
        if hover_until is not None and sim.time < hover_until:
            sim.world.gripper = where(sim, sim.time - (hover_until - 3.0))
        sim.step()
    waits = [a for a in sim.actions if a.kind == "wait"]
    return waits, _person(sim, "fetch_from_storage", "cereal")[0], hover_until


def test_the_person_waits_while_the_robots_moving_gripper_is_at_what_they_want(
    routine_a: Routine,
) -> None:
    """A gripper hovering over the cereal in storage (moving a few mm each tick, as while
    it descends or closes) holds the fetch back; once it goes still the person fetches."""

    def over_the_cereal(sim: DeskSim, _: float) -> tuple:
        x, y, z = sim.world.position("cereal")
        return (x, y, z + 0.08 + 0.01 * (sim.world.tick % 2))

    waits, fetch, hover_until = _hover_during_fetch(routine_a, over_the_cereal)
    assert len(waits) == 1 and "gripper is at the cereal" in waits[0].reaction
    # It waited out the hover and then the gripper's stillness, and no longer.
    assert hover_until - 0.2 <= waits[0].t_end <= hover_until + 1.5 + 0.2
    assert fetch.t_start >= waits[0].t_end - 1e-6


def test_the_person_does_not_reach_across_the_robots_moving_hand(routine_a: Routine) -> None:
    """The seated person's reach to the shelf crosses the desk towards the robot. A hand
    moving halfway along that reach, above the desk, holds it back until it goes still; the
    same hand moving over the trash, off the way, does not."""

    def on_the_way(sim: DeskSim, _: float) -> tuple:
        sx, sy, sz = sim.world.layout.person("seated", "", None).shoulders[1]
        cx, cy, _ = sim.world.position("cereal")
        return ((sx + cx) / 2, (sy + cy) / 2, 0.95 + 0.01 * (sim.world.tick % 2))

    waits, fetch, hover_until = _hover_during_fetch(routine_a, on_the_way)
    assert len(waits) == 1 and "in the way of the reach" in waits[0].reaction
    assert hover_until - 0.2 <= waits[0].t_end <= hover_until + 1.5 + 0.2
    assert fetch.t_start >= waits[0].t_end - 1e-6

    def over_the_trash(sim: DeskSim, _: float) -> tuple:
        return (0.45, -0.5, 0.95 + 0.01 * (sim.world.tick % 2))

    waits, fetch, hover_until = _hover_during_fetch(routine_a, over_the_trash)
    assert waits == [] and fetch.t_start < hover_until - 2.0
