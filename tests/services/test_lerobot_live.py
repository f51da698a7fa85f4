"""Demonstrations recorded from the live robot_sim, a tiny ACT trained on them, and the
LeRobot policy driving robot_sim's physical FR3 over the bus, with real processes.

robot_sim (``--arm physical --render 64x48``) and the executor service (``--arm bus
--record-demos DIR``) on loopback Zenoh: the skill carries T2 out; the dataset holds that
episode, each frame the state of a RobotState and the action of the ArmCommand that
answered it, the images at the recorded size. A tiny ACT trains three steps on it; an
executor with ``--policy lerobot --checkpoint`` drives the arm on a new day (commands
applied: the joints move) and the task ends with a reason (a 3-step model does not carry
it out). robot_sim restarted without ``--render``: the next task fails at once, the reason
naming the missing views and the flag. Waits on messages, never on sleeps.
"""

from __future__ import annotations

import numpy as np
import pytest

from pam.executor.demos import ACTION_NAMES, STATE_NAMES, open_demos
from pam.executor.status import Phase
from pam.executor.training import train_tiny_act
from tests.services.conftest import ep, free_port
from tests.services.test_arm_faults import Bus, _client, _dispatch, _final
from tests.services.test_robot_sim_arm import ROBOT

pytestmark = pytest.mark.slow
T1 = "Pick up the cereal and place it next to the person."
T2 = "Pick up the milk and place it next to the person."
VIEWS = ("left_back", "right_back", "wrist")
W, H = 64, 48


def _sim(spawn, hub_port: int, *extra: str):
    """Day 1, seed 0, the physical arm, 8x real time; ``extra``: the render flags."""
    return spawn(
        "robot_sim", "serve", "robot_sim", "--routine", "scenario_a", "--day", "1", "--seed",
        "0", "--rate", "8", "--max-steps", "3000", "--perception", "perfect", "--arm",
        "physical", "--robot", ROBOT, "--zenoh-listen", ep(free_port()), "--zenoh-connect",
        ep(hub_port), *extra,
    )  # fmt: skip


def _executor(spawn, hub_port: int, port: int, *extra: str):
    return spawn(
        "executor", "serve", "executor", "--world", "robot_sim", "--arm", "bus", "--robot",
        ROBOT, "--addr", f"127.0.0.1:{port}", "--zenoh-connect", ep(hub_port), *extra,
    )  # fmt: skip


def _new_day(bus: Bus, n: int):
    """The first RobotState of a robot_sim started after ``n`` states were seen."""
    assert bus.states.wait(lambda items: len(items) > n, 90.0), "robot_sim did not come up"
    return bus.states.items[n]


def _targets(commands, t0: float, t1: float) -> list:
    return [c for c in commands if c.HasField("ee_target") and t0 <= c.time.t_s <= t1]


def _vector(c) -> np.ndarray:
    p, o = c.ee_target.position, c.ee_target.orientation
    quat = np.array([o.w, o.x, o.y, o.z])
    quat = quat / np.linalg.norm(quat)
    return np.array([p.x, p.y, p.z, *(quat if quat[0] >= 0 else -quat), c.gripper_width])


def test_live_demos_train_an_act_that_drives_the_arm_and_fails_without_renders(
    spawn, hub, tmp_path
) -> None:
    session, hub_port = hub
    bus = Bus(session)
    render = ("--render", f"{W}x{H}", "--render-fps", "10")
    root, ckpt = tmp_path / "live_demos", tmp_path / "ckpt"

    # 1. Record: the skill carries T2 out; SIGTERM finalises the dataset. (Each executor
    # is up before its robot_sim starts the day, so the task runs at the day's start.)
    port = free_port()
    rec = _executor(spawn, hub_port, port, "--record-demos", str(root), "--record-size", f"{W}x{H}")
    with _client(port, rec) as ex:
        sim = _sim(spawn, hub_port, *render)
        _new_day(bus, 0)
        stream = ex.watch()
        task = _dispatch(ex, bus, T2, 1, until=20.0)
        final = _final(stream, task.task_id)
    assert final.phase is Phase.SUCCEEDED, (final, rec.output()[-3000:])
    assert rec.terminate() == 0, rec.output()[-3000:]
    assert "demos: 1 episodes" in rec.output(), rec.output()[-3000:]
    assert sim.terminate() == 0, sim.output()[-3000:]

    ds = open_demos(root)
    assert ds.meta.total_episodes == 1 and ds.meta.fps == 20
    assert set(ds.meta.tasks.index) == {T2}
    for view in VIEWS:
        assert tuple(ds.meta.features[f"observation.images.{view}"]["shape"]) == (H, W, 3)
    assert ds.meta.features["observation.state"]["names"] == STATE_NAMES
    assert ds.meta.features["action"]["names"] == ACTION_NAMES
    table = ds.hf_dataset.select_columns(["action", "observation.state"]).with_format("numpy")
    actions, states = np.stack(table["action"]), np.stack(table["observation.state"])
    n = len(ds)
    assert n == len(actions) > 100, n  # the skill's pick and place: seconds at 20 Hz
    # Frame by frame, the action is the ArmCommand the executor published for that tick
    # (after it, at most the hold at the release) and the state the RobotState it answered.
    sent = _targets(bus.commands.items, 0.0, final.time)
    first = next(k for k, c in enumerate(sent) if np.allclose(_vector(c), actions[0], atol=1e-5))
    assert len(sent) - (first + n) <= 2, (len(sent), first, n)
    ours = sent[first : first + n]
    assert np.allclose(np.stack([_vector(c) for c in ours]), actions, atol=1e-5)
    by_time = {round(s.time.t_s, 4): s for s in bus.states.items}
    answered = np.array([by_time[round(c.time.t_s, 4)].q for c in ours])
    assert np.allclose(states[:, :7], answered, atol=1e-5)
    image = ds[0]["observation.images.wrist"]
    assert tuple(image.shape) == (3, H, W) and float(image.max()) > float(image.min())

    # 2. Train a tiny ACT on the live demonstrations.
    report = train_tiny_act(root, ckpt, steps=3, batch_size=2)
    assert len(report.losses) == 3 and np.all(np.isfinite(report.losses))

    # 3. The LeRobot policy drives the arm on a new day (frames from robot_sim's renders).
    port = free_port()
    args = ("--policy", "lerobot", "--checkpoint", str(ckpt), "--max-task-time", "4")
    exe = _executor(spawn, hub_port, port, *args)
    with _client(port, exe) as ex:
        seen, commands = len(bus.states.items), len(bus.commands.items)
        sim = _sim(spawn, hub_port, *render)
        _new_day(bus, seen)
        stream = ex.watch()
        task = _dispatch(ex, bus, T1, 0, until=20.0)
        final = _final(stream, task.task_id)
        # A 3-step model does not carry the task out: it ends with a reason, not a crash.
        assert final.phase is Phase.FAILED and final.reason, final
        assert not final.reason.startswith("internal error"), (final, exe.output()[-3000:])
        sent = _targets(bus.commands.items[commands:], task.time, final.time)
        assert len(sent) >= 20, len(sent)  # over a second of the arm's time at 20 Hz
        during = [s for s in bus.states.items[seen:] if task.time <= s.time.t_s <= final.time]
        q = np.array([s.q for s in during])
        assert np.abs(q - q[0]).max() > 0.01, "the arm did not follow the policy's commands"

        # 4. robot_sim again, without --render: the task fails naming the missing views.
        assert sim.terminate() == 0, sim.output()[-3000:]
        seen = len(bus.states.items)
        sim = _sim(spawn, hub_port)
        _new_day(bus, seen)
        task = _dispatch(ex, bus, T1, 0, until=20.0)
        final = _final(stream, task.task_id)
    assert final.phase is Phase.FAILED, final
    assert final.reason.startswith("no camera frame of view 'left_back', 'right_back', 'wrist'")
    assert "start robot_sim with --render WxH" in final.reason, final
    assert exe.terminate() == 0, exe.output()[-3000:]
    assert sim.terminate() == 0, sim.output()[-3000:]
    for proc in (rec, exe):
        assert "Traceback" not in proc.output(), proc.output()[-3000:]
