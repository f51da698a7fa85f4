"""``RobotSimService``: plays DeskSim days in simulated time and publishes them on Zenoh.

What goes on the bus is what a camera-based perception module would publish: per tick
(1 / tick_hz simulated seconds) the perceived scene events and the tracker's scene state
(both with the configured perception noise), and the arm state; at ``render_fps`` the left_back,
right_back and wrist renders (:mod:`pam_robot_sim_service.renders`); at 10 Hz of wall time
the ClockTick (robot_sim owns time for simulated days), or with ``lockstep`` one ClockTick per
tick, the next only once every participant acked it (``pam.bus.lockstep``); at the end of
each day a DayEnd.
Pick-and-place requests (``keys.SIM_PICK_PLACE``) and event-history queries
(``keys.SIM_EVENTS``) are queued by the Zenoh callback
and answered by the simulation loop between ticks, so the DeskSim is only touched by one
thread and a reply names the simulated time it was decided at.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from pathlib import Path

import zenoh

from pam.bus import keys
from pam.bus.keys import SIM_EVENTS, SIM_PICK_PLACE
from pam.bus.lockstep import Coordinator
from pam.bus.service import declare_health
from pam.bus.session import open_session, publish
from pam.day import DayWriter
from pam.opengl import choose_platform
from pam.perception import wire as perception_wire
from pam.sim.desk import DayResult, DeskSim
from pam.sim.generate import write_logs
from pam.sim.perception import PERCEPTION_PRESETS, Perception
from pam.sim.routine import Routine, load_routine
from pam.v1 import common_pb2, decision_pb2
from pam_robot_sim_service import wire
from pam_robot_sim_service.arm import BusArm, state_pb
from pam_robot_sim_service.config import RobotSimConfig

CLOCK_PERIOD_S = 0.1  # ClockTick at 10 Hz of wall time
STATE_HZ = 10.0  # SceneState at 10 Hz of simulated time
# After the last DayEnd, give the transport this long to flush before the session closes.
LINGER_S = 0.5


class RobotSimService:
    """One robot_sim process: ``run`` plays the configured days until done or ``stop``."""

    def __init__(self, config: RobotSimConfig, stop: threading.Event | None = None) -> None:
        self.config = config
        self.stop = stop or threading.Event()
        self.routine: Routine = load_routine(config.routine)
        self.perception = Perception(
            PERCEPTION_PRESETS[config.perception],
            config.captions,
            structured=not config.caption_only,
        )
        self.steps = 0
        self._requests: queue.SimpleQueue[zenoh.Query] = queue.SimpleQueue()
        self._sim: DeskSim | None = None
        self._arm: BusArm | None = None  # the physical arm (--arm physical)
        self._lockstep: Coordinator | None = None

    # -- the run loop -----------------------------------------------------------------

    def run(self) -> int:
        """Play the days; returns the exit status (0: played out or stopped)."""
        cfg = self.config
        choose_platform()  # headless renders; a no-op after pam's entry point chose it
        with open_session(cfg.zenoh) as session:
            self.session = session
            qable = session.declare_queryable(SIM_PICK_PLACE.key(cfg.robot), self._requests.put)
            history = session.declare_queryable(SIM_EVENTS.key(cfg.robot), self._requests.put)
            self._pub_events = session.declare_publisher(
                keys.SCENE_EVENTS.key(cfg.robot),
                encoding=keys.encoding_of(keys.SCENE_EVENTS.message),
                congestion_control=zenoh.CongestionControl.BLOCK,  # events are never dropped
            )
            if cfg.arm == "physical":
                self._arm = BusArm(session, cfg.robot, lockstep=cfg.lockstep)
            if cfg.lockstep:
                self._lockstep = Coordinator(
                    session, cfg.robot, expect=cfg.lockstep_expect, timeout_s=cfg.lockstep_timeout
                )
            # Declared last: a peer that sees the token also sees the queryables.
            token = declare_health(session, cfg.robot, "robot_sim")
            print(
                f"robot_sim playing {self.routine.name} day {cfg.day}..{cfg.day + cfg.days - 1}"
                f" on pam/{cfg.robot} (rate {cfg.rate or 'max'}"
                f"{', lockstep' if cfg.lockstep else ''})",
                flush=True,
            )
            try:
                if self._lockstep is not None:
                    self._lockstep.join(self.stop, cfg.lockstep_timeout)
                for day in range(cfg.day, cfg.day + cfg.days):
                    if self.stop.is_set() or self._out_of_steps():
                        break
                    self._play_day(day)
                if cfg.hold:
                    while not self.stop.wait(0.05):
                        self._answer_requests()
                elif not self.stop.is_set():
                    time.sleep(LINGER_S)
            finally:
                qable.undeclare()
                history.undeclare()
                self._pub_events.undeclare()
                if self._arm is not None:
                    self._arm.close()
                token.undeclare()
                if self._lockstep is not None:
                    self._lockstep.close()
        return 0

    def _out_of_steps(self) -> bool:
        return self.config.max_steps is not None and self.steps >= self.config.max_steps

    def _play_day(self, day: int) -> None:
        cfg, routine = self.config, self.routine
        sim = DeskSim(routine, cfg.variant, cfg.seed, day=day, perception=self.perception)
        self._sim = sim
        renders = None
        if cfg.render is not None:
            from pam_robot_sim_service.renders import DayRenders  # MuJoCo only when rendering

            renders = DayRenders(self.session, cfg, routine.objects)
        dt = 1.0 / routine.tick_hz
        state_every = max(1, round(routine.tick_hz / STATE_HZ))
        wall0 = time.monotonic()
        if self._arm is not None:  # the physical arm in DeskSim's arm slot (each step runs it)
            pace = (lambda t_s: wall0 + t_s / cfg.rate) if cfg.rate > 0 else None
            self._arm.start_day(sim, pace, lambda: self._publish_scene(sim))
            wall0 = time.monotonic()  # the desk is built and settled: the clock starts now
        next_clock = wall0
        ticks = 0
        if self._lockstep is not None:  # the day's start: everyone at t=0 before the first step
            self._clock(day, sim.time, wall0, wall0, running=True)
        try:
            while not sim.done and not self.stop.is_set() and not self._out_of_steps():
                t = sim.time
                for event in sim.step():
                    msg = perception_wire.event_to_pb(event, day)
                    self._pub_events.put(msg.SerializeToString())
                if self._arm is None and ticks % state_every == 0 and sim.last_seen is not None:
                    self._publish_scene(sim)
                    publish(
                        self.session,
                        keys.ARM_STATE.key(cfg.robot),
                        wire.arm_state_to_pb(sim.world, day, sim.hand.holding),
                    )
                if renders is not None:  # the physical arm's pose, if any (one render a tick)
                    renders.publish(sim, day, t, self._arm.live if self._arm else None)
                self._answer_requests()
                ticks += 1
                self.steps += 1
                now = time.monotonic()
                if self._lockstep is not None:  # every tick, with the time after its step
                    self._clock(day, sim.time, wall0, now, running=True)
                elif now >= next_clock:
                    self._clock(day, t, wall0, now, running=True)
                    next_clock = now + CLOCK_PERIOD_S
                if cfg.rate > 0:
                    self.stop.wait(max(0.0, wall0 + ticks * dt / cfg.rate - time.monotonic()))
        finally:
            if renders is not None:
                renders.close()
            if self._arm is not None:
                print(self._arm.end_day(), flush=True)
        result = sim.result()
        recording = self._write_day(sim, result) if cfg.out is not None else None
        end = wire.sim_time(day, result.end_time)
        self._clock(day, result.end_time, wall0, time.monotonic(), running=False)
        publish(
            self.session,
            keys.DAY_END.key(cfg.robot),
            decision_pb2.DayEnd(time=end, recording_dir=str(recording or "")),
        )
        print(f"robot_sim day {day} ended at t={result.end_time:.1f}s ({ticks} ticks)", flush=True)
        if self._lockstep is not None:
            print(f"robot_sim day {day}: {time.monotonic() - wall0:.1f} s wall, "
                  f"{self._lockstep.waited_s:.1f} s of it waiting for "
                  f"{', '.join(self._lockstep.participants) or 'no participant'}", flush=True)  # fmt: skip
            self._lockstep.waited_s = 0.0
        self._sim = None

    def _publish_scene(self, sim: DeskSim) -> None:
        """The tracker's latest report (with the physical poses when the arm is physical)."""
        if sim.last_seen is None:
            return
        publish(self.session, keys.SCENE_STATE.key(self.config.robot), state_pb(sim, self._arm))

    def _clock(self, day: int, t: float, wall0: float, now: float, *, running: bool) -> None:
        rate = self.config.rate or (t / (now - wall0) if now > wall0 else 1.0)
        if self._lockstep is not None:
            self._lockstep.tick(day, t, running=running, rate=rate, poll=self._poll, stop=self.stop)
            return
        publish(
            self.session,
            keys.CLOCK.key(self.config.robot),
            common_pb2.ClockTick(now=wire.sim_time(day, t), rate=rate, day_running=running),
        )

    def _poll(self) -> None:
        """While a lockstep tick waits for its acks: pick-and-place requests, and the
        physical arm's ErrorRecovery sent before a task's first tick."""
        self._answer_requests()
        if self._arm is not None:
            self._arm.poll()

    # -- pick-and-place requests ------------------------------------------------------

    def _answer_requests(self) -> None:
        while True:
            try:
                query = self._requests.get_nowait()
            except queue.Empty:
                return
            try:
                if str(query.key_expr) == SIM_EVENTS.key(self.config.robot):
                    self._replay_events(query)
                    continue
                reply = self._decide(query.payload.to_bytes() if query.payload else b"")
                query.reply(
                    SIM_PICK_PLACE.key(self.config.robot),
                    json.dumps(reply),
                    encoding=zenoh.Encoding.APPLICATION_JSON,
                )
            finally:
                query.drop()

    def _replay_events(self, query: zenoh.Query) -> None:
        """Answer a history query: every event perceived so far today, one reply each."""
        if self._sim is None:
            return
        key = SIM_EVENTS.key(self.config.robot)
        encoding = keys.encoding_of(keys.SCENE_EVENTS.message)
        day = self._sim.day
        for event in list(self._sim.events):
            msg = perception_wire.event_to_pb(event, day)
            query.reply(key, msg.SerializeToString(), encoding=encoding)

    def _decide(self, body: bytes) -> dict:
        sim = self._sim
        if sim is None:
            return {"accepted": False, "reason": "no day is running", "day": 0, "t_s": 0.0}
        stamp = {"day": sim.day, "t_s": round(sim.time, 3)}
        if self._arm is not None:
            why = "robot_sim runs the physical arm (--arm physical): command it on arm/command"
            return {"accepted": False, "reason": why, **stamp}
        try:
            request = json.loads(body or b"{}")
            if not isinstance(request, dict):
                raise ValueError("the request must be a JSON object")
            if "task" in request:
                reply = sim.perform(request["task"])
            elif "object" in request and "destination" in request:
                reply = sim.pick_place(str(request["object"]), str(request["destination"]))
            else:
                raise ValueError('expected {"task": ...} or {"object": ..., "destination": ...}')
        except (ValueError, KeyError, IndexError, TypeError) as exc:
            return {"accepted": False, "reason": f"bad request: {exc}", **stamp}
        return {"accepted": reply.accepted, "reason": reply.reason, **stamp}

    # -- the ground-truth day folder --------------------------------------------------

    def _write_day(self, sim: DeskSim, result: DayResult) -> Path:
        """Write the day (pam.day/v2 without frames, truth/ included) as ``out/day_NN``."""
        assert self.config.out is not None
        writer = DayWriter(self.config.out, result.day)
        with writer as tmp:
            write_logs(tmp, self.routine, sim, result, self.config.seed)
        return writer.final.resolve()
