"""Lockstep: robot_sim advances a tick only when every participant is done with the last one.

A simulator's synchronous mode on the bus, so that one seed gives the same day on any machine
at any load. The ``Coordinator`` (robot_sim) publishes a ``ClockTick`` with ``lockstep`` set,
its ``seq`` (0 at the day's start, before any step) and ``waiting_for`` (the participants it
waits for), then waits until each of them has published a ``LockstepAck`` for that tick. A
``Participant`` (camera, predictor, executor) declares the liveliness token
``pam/<robot>/lockstep/<name>`` and acks on the same key once it has handled everything
stamped up to the tick. Followers hold time at the tick (``RemoteClock``), never past it.

Order on the bus is kept per publisher: what robot_sim published before a tick arrives before
it, and what a participant published before its ack (the camera's feed frames) arrives before
that ack. So a participant that reads another's output names it in ``after`` and is handed a
tick only once those upstream participants acked it: the predictor waits for the camera's
ack (the tick's frames are in), the executor for the predictor's (a dispatch of that tick is
in). A participant whose token disappears (it stopped or crashed; after the Zenoh lease) is
no longer waited for; one alive but silent past the coordinator's ``timeout_s`` is logged and
skipped until it acks again, so no participant can hang the day. Free-running ticks
(``lockstep`` false) pass straight to the clock; a participant costs nothing then.

A task's end reaches the predictor by construction too: a decision asks the executor
(gRPC ``GetTask``) when its stream has not brought the end yet, and the executor records an
end before it answers the RobotState that ended it, which robot_sim waits for before the
tick. One input still travels beside the bus's order, so its timing is kept by margin: the
scene state an executor checks a dispatch against (published by robot_sim before the tick
the predictor decided on, so it is normally long in).
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable, Iterable

import zenoh

from pam.bus.clock import RemoteClock
from pam.bus.keys import CLOCK, lockstep_key, lockstep_pattern
from pam.bus.session import publish, subscribe
from pam.v1 import common_pb2

log = logging.getLogger(__name__)
ClockTick = common_pb2.ClockTick
TickId = tuple[int, int]  # (day, seq)
READY_POLL_S = 0.0005  # how often a ``ready`` predicate is asked again


def tick_id(tick: ClockTick) -> TickId:
    return (tick.now.day, tick.seq)


def _newer(ident: TickId, than: TickId) -> bool:
    """Whether tick ``ident`` comes after ``than``: seq 0 starts a day over (a replayed day
    included); otherwise later in the same day or a later day."""
    if ident == than:
        return False
    day, seq = ident
    return seq == 0 or day > than[0] or (day == than[0] and seq > than[1])


def _name_of(key: zenoh.KeyExpr) -> str:
    return str(key).rsplit("/", 1)[-1]


class _Members:
    """The participants whose lockstep token is alive (a liveliness subscriber, with history).

    Tokens are counted per name: a restarted service declares its new token while the dead
    one's still waits for its lease to end, and the name stays alive through that.
    """

    def __init__(self, session: zenoh.Session, robot: str, changed: Callable[[str, bool], None]):
        self._changed = changed
        self._tokens: collections.Counter[str] = collections.Counter()
        self._lock = threading.Lock()
        self._sub = session.liveliness().declare_subscriber(
            lockstep_pattern(robot), self._on, history=True
        )

    def _on(self, sample: zenoh.Sample) -> None:
        name = _name_of(sample.key_expr)
        with self._lock:
            self._tokens[name] += 1 if sample.kind == zenoh.SampleKind.PUT else -1
            alive = self._tokens[name] > 0
        self._changed(name, alive)

    def close(self) -> None:
        self._sub.undeclare()


class Participant:
    """One service's side: ticks go to ``clock`` once upstream acked them; ``ack`` when done.

    ``on_release(tick)`` runs on the participant's thread right after a lockstep tick reached
    the clock (the camera queues it behind the frames it still has to forward). Either the
    service calls ``ack(tick)`` when it is done (``pending()`` / ``wait_pending()`` give the
    tick to handle), or ``ready(tick)`` says when it is and the participant acks by itself
    (the executor: idle, or its arm waits for a later time). Create it after the service's
    other subscriptions: its token, declared last, tells robot_sim to wait for it.
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        name: str,
        clock: RemoteClock | None = None,
        *,
        after: Iterable[str] = (),
        on_release: Callable[[ClockTick], None] | None = None,
        ready: Callable[[ClockTick], bool] | None = None,
    ) -> None:
        self.session, self.robot, self.name = session, robot, name
        self.clock = clock or RemoteClock()
        self.after = tuple(after)
        self.on_release, self.ready = on_release, ready
        self._cond = threading.Condition()
        self._pending: ClockTick | None = None  # the newest lockstep tick not released yet
        self._released: ClockTick | None = None
        self._released_id: TickId = (0, -1)
        self._acked_id: TickId = (0, -1)
        self._resend = False
        self._closed = False
        self._live: set[str] = set()
        self._upstream_acks = {u: collections.deque(maxlen=16) for u in self.after}
        self.acks = 0
        self._subs = [
            subscribe(session, CLOCK.key(robot), ClockTick, self._on_tick),
            subscribe(session, lockstep_pattern(robot), common_pb2.LockstepAck, self._on_ack),
        ]
        self._members = _Members(session, robot, self._on_member)
        self._thread = threading.Thread(target=self._run, daemon=True, name=f"lockstep-{name}")
        self._thread.start()
        self._token = session.liveliness().declare_token(lockstep_key(robot, name))

    # --- Zenoh callbacks (short; no Zenoh calls) ---------------------------------------------
    def _on_tick(self, tick: ClockTick) -> None:
        if not tick.lockstep:
            self.clock.on_tick(tick)
            return
        ident = tick_id(tick)
        with self._cond:
            if ident == self._released_id:
                self._resend |= ident == self._acked_id  # a resent tick we already acked
            elif _newer(ident, self._released_id) and (
                self._pending is None or _newer(ident, tick_id(self._pending))
            ):
                self._pending = tick
            self._cond.notify_all()

    def _on_ack(self, ack: common_pb2.LockstepAck) -> None:
        if ack.participant in self._upstream_acks:
            with self._cond:
                self._upstream_acks[ack.participant].append((ack.time.day, ack.seq))
                self._cond.notify_all()

    def _on_member(self, name: str, alive: bool) -> None:
        with self._cond:
            (self._live.add if alive else self._live.discard)(name)
            self._cond.notify_all()

    # --- the participant's thread ------------------------------------------------------------
    def _releasable(self, tick: ClockTick) -> bool:
        ident = tick_id(tick)
        return all(
            ident in self._upstream_acks[u]
            for u in self.after
            if u in tick.waiting_for and u in self._live
        )

    def _run(self) -> None:
        while True:
            with self._cond:
                while not self._closed and not self._resend:
                    if self._pending is not None and self._releasable(self._pending):
                        break
                    self._cond.wait(0.1)
                if self._closed:
                    return
                if self._resend:
                    self._resend, tick = False, self._released
                    resend = True
                else:
                    tick, self._pending, resend = self._pending, None, False
            if resend:
                self._publish_ack(tick)
                continue
            self.clock.on_tick(tick)
            with self._cond:
                self._released, self._released_id = tick, tick_id(tick)
                self._cond.notify_all()
            try:
                if self.on_release is not None:
                    self.on_release(tick)
                if self.ready is not None:
                    self._ack_when_ready(tick)
            except Exception:  # a bug in the service's hook: robot_sim's timeout says so
                log.exception("lockstep %s: tick %d of day %d", self.name, tick.seq, tick.now.day)

    def _ack_when_ready(self, tick: ClockTick) -> None:
        while not self.ready(tick):
            with self._cond:
                if self._closed or self._pending is not None:  # robot_sim moved on without us
                    return
            time.sleep(READY_POLL_S)
        self.ack(tick)

    # --- the service's side ------------------------------------------------------------------
    def pending(self) -> ClockTick | None:
        """The released lockstep tick not acked yet, or None (free running, or all acked)."""
        with self._cond:
            return self._released if self._acked_id != self._released_id else None

    def wait_pending(self, timeout: float) -> ClockTick | None:
        """``pending()``, waiting up to ``timeout`` seconds for a tick to be released."""
        with self._cond:
            self._cond.wait_for(lambda: self._acked_id != self._released_id, timeout)
            return self._released if self._acked_id != self._released_id else None

    def ack(self, tick: ClockTick) -> None:
        """Say that everything stamped up to ``tick`` is handled (a stale tick is ignored)."""
        ident = tick_id(tick)
        with self._cond:
            if ident != self._released_id or ident == self._acked_id:
                return
            self._acked_id = ident
            self._cond.notify_all()
        self._publish_ack(tick)

    def _publish_ack(self, tick: ClockTick) -> None:
        self.acks += 1
        msg = common_pb2.LockstepAck(participant=self.name, seq=tick.seq, time=tick.now)
        publish(self.session, lockstep_key(self.robot, self.name), msg)

    def close(self) -> None:
        """Withdraw the token (robot_sim stops waiting for this participant) and stop."""
        self._token.undeclare()
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join(timeout=2.0)
        self._members.close()
        for sub in self._subs:
            sub.undeclare()


class Coordinator:
    """robot_sim's side: ``tick`` publishes one lockstep tick and waits for its acks.

    ``expect``: participants to wait for (``join``) before a day's first tick, so that a
    stack started together does not begin without them. ``timeout_s``: how long one tick
    waits for a silent participant before going on without it (logged); ``resend_s``: how
    often a tick still missing acks is published again (a participant that joined while it
    was on the way, routes still being set up at a day's start).
    """

    def __init__(
        self,
        session: zenoh.Session,
        robot: str,
        *,
        expect: Iterable[str] = (),
        timeout_s: float = 60.0,
        resend_s: float = 1.0,
        echo: Callable[[str], None] = lambda s: print(s, flush=True),
    ) -> None:
        if timeout_s <= 0 or resend_s <= 0:
            raise ValueError(f"timeouts must be positive, got {timeout_s}, {resend_s}")
        self.session, self.robot = session, robot
        self.expect = tuple(expect)
        self.timeout_s, self.resend_s, self.echo = timeout_s, resend_s, echo
        self._cond = threading.Condition()
        self._live: set[str] = set()
        self._skipped: set[str] = set()  # silent past the timeout: not waited for until they ack
        self._acked: set[str] = set()  # who acked the current tick
        self._current: TickId = (0, -1)
        self._notes: list[str] = []
        self.day, self.seq = 0, -1
        self.ticks = 0
        self.waited_s = 0.0  # wall time spent waiting for acks (the participants' share)
        self._sub = subscribe(
            session, lockstep_pattern(robot), common_pb2.LockstepAck, self._on_ack
        )
        self._members = _Members(session, robot, self._on_member)

    def _on_member(self, name: str, alive: bool) -> None:
        with self._cond:
            if alive and name not in self._live:
                self._live.add(name)
                self._notes.append(f"lockstep: {name} joined (at {self._where()})")
            elif not alive and name in self._live:
                self._live.discard(name)
                self._notes.append(
                    f"lockstep: {name} left (at {self._where()}); no longer waited for"
                )
            self._cond.notify_all()

    def _on_ack(self, ack: common_pb2.LockstepAck) -> None:
        with self._cond:
            if (ack.time.day, ack.seq) == self._current:
                self._acked.add(ack.participant)
            if ack.participant in self._skipped:
                self._skipped.discard(ack.participant)
                self._notes.append(f"lockstep: {ack.participant} acks again; waited for")
            self._cond.notify_all()

    def _where(self) -> str:
        day, seq = self._current
        return f"day {day} tick {seq}" if seq >= 0 else "the start"

    @property
    def participants(self) -> list[str]:
        with self._cond:
            return sorted(self._live)

    def join(self, stop: threading.Event, timeout_s: float) -> list[str]:
        """Wait until every expected participant is live; the ones still missing."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not stop.is_set():
                missing = [n for n in self.expect if n not in self._live]
                left = deadline - time.monotonic()
                if not missing or left <= 0:
                    break
                self._cond.wait(min(left, 0.1))
            missing = [n for n in self.expect if n not in self._live]
        self._flush_notes()
        if missing:
            self.echo(f"lockstep: {', '.join(missing)} did not join within {timeout_s:g} s")
        return missing

    def tick(
        self,
        day: int,
        t: float,
        *,
        running: bool = True,
        rate: float = 0.0,
        poll: Callable[[], None] = lambda: None,
        stop: threading.Event | None = None,
    ) -> None:
        """Publish tick ``seq`` of ``day`` at time ``t`` (seq 0 on a new day) and return once
        every participant it waits for acked it, left, or stayed silent ``timeout_s``.
        ``poll`` runs about every millisecond meanwhile (robot_sim answers its queries)."""
        self.seq = self.seq + 1 if day == self.day else 0
        self.day = day
        with self._cond:
            waiting = sorted(self._live - self._skipped)
            self._current, self._acked = (day, self.seq), set()
        msg = ClockTick(
            now=common_pb2.SimTime(day=day, t_s=t),
            rate=rate,
            day_running=running,
            lockstep=True,
            seq=self.seq,
            waiting_for=waiting,
        )
        key = CLOCK.key(self.robot)
        publish(self.session, key, msg)
        start = time.monotonic()
        resend_at = start + self.resend_s
        while stop is None or not stop.is_set():
            poll()
            with self._cond:
                missing = [n for n in waiting if n in self._live and n not in self._acked]
                if missing:
                    self._cond.wait(0.001)
                    missing = [n for n in waiting if n in self._live and n not in self._acked]
            now = time.monotonic()
            if not missing:
                break
            if now - start >= self.timeout_s:
                with self._cond:
                    self._skipped.update(missing)
                self.echo(
                    f"lockstep: day {day} tick {self.seq} (t={t:.1f} s): no ack from "
                    f"{', '.join(missing)} within {self.timeout_s:g} s; going on without it "
                    "until it acks again"
                )
                break
            if now >= resend_at:
                publish(self.session, key, msg)
                resend_at = now + self.resend_s
        self.ticks += 1
        self.waited_s += time.monotonic() - start
        self._flush_notes()

    def _flush_notes(self) -> None:
        with self._cond:
            notes, self._notes = self._notes, []
        for note in notes:
            self.echo(note)

    def close(self) -> None:
        self._members.close()
        self._sub.undeclare()
