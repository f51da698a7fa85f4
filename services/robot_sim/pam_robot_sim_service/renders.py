"""``DayRenders``: robot_sim's camera views of one day on the bus (``--render WxH``).

At ``render_fps`` frames per simulated second: the left_back and right_back views (the
camera service pairs them into the feed) and, unless ``--no-wrist``, the wrist view (view
``wrist``, the FR3's ``fr3/wrist_cam``: the LeRobot policy's third camera, the dashboard's
wrist panel), each a JPEG ``Frame`` on ``pam/<robot>/camera/<view>/raw`` stamped
``seq / render_fps`` of the day. The world changes once a tick, so the scene is posed and
rendered at most once per tick (frames due at the same tick share the pixels, new stamps).
With the physical arm the scene is posed from the arm's MuJoCo state
(:class:`pam.sim.scene_mirror.SceneMirror`: the joints, the fingers, what the gripper
holds); with the scripted arm, from the world (the kinematic arm at the gripper point).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import zenoh

from pam.bus import keys
from pam.bus.session import publish
from pam.sim.desk import DeskSim
from pam.sim.live_arm import LiveArm
from pam.sim.routine import ObjectSpec
from pam.sim.scene import BACK_VIEWS, DeskScene
from pam.sim.scene_mirror import SceneMirror
from pam_robot_sim_service import wire
from pam_robot_sim_service.config import RobotSimConfig

WRIST_VIEW = "wrist"


class DayRenders:
    """The renders of one day: build when the day starts, :meth:`publish` after every tick
    (with the physical arm, if any), :meth:`close` when the day ends."""

    def __init__(
        self, session: zenoh.Session, config: RobotSimConfig, objects: Sequence[ObjectSpec]
    ) -> None:
        assert config.render is not None
        self.session, self.config = session, config
        self.scene = DeskScene(objects, *config.render)
        self.views = (*BACK_VIEWS, WRIST_VIEW) if config.wrist else BACK_VIEWS
        self.next_frame = 0
        self._mirror: SceneMirror | None = None

    def publish(self, sim: DeskSim, day: int, t: float, live: LiveArm | None) -> None:
        """Publish every frame due by simulated time ``t`` (the tick just played)."""
        cfg = self.config
        frames: list[tuple[str, np.ndarray]] = []
        while self.next_frame / cfg.render_fps <= t + 1e-9:
            if not frames:
                self._pose(sim, live)
                frames = [(view, self._render(view)) for view in self.views]
            t_s = self.next_frame / cfg.render_fps
            for view, rgb in frames:
                frame = wire.jpeg_frame(rgb, view, day, t_s, self.next_frame, cfg.jpeg_quality)
                publish(self.session, keys.CAMERA_RAW.key(cfg.robot, view=view), frame)
            self.next_frame += 1

    def _pose(self, sim: DeskSim, live: LiveArm | None) -> None:
        if live is None:
            self.scene.update(sim.world)
            return
        if self._mirror is None or self._mirror.source is not live.model:
            self._mirror = SceneMirror(self.scene, live.model)
        self._mirror.apply(sim.world, live.data)

    def _render(self, view: str) -> np.ndarray:
        return self.scene.render_wrist() if view == WRIST_VIEW else self.scene.render(view)

    def close(self) -> None:
        self.scene.close()
