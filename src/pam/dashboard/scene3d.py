"""The 3D view of the desk: furniture, the routine's objects as their shapes, the person, the FR3.

Entity paths under ``world/``: ``desk``, ``storage``, ``trash``, ``chair`` (static boxes from
:mod:`pam.sim.layout`, the one desk's geometry), ``objects/<name>`` (a box, cylinder or
laptop slab in the routine's colour, logged when it moves), ``person`` (line strips of the
mannequin's key points, from the perceived posture and activity), and the arm:
``arm/fr3/<link>`` (each link's collision mesh, posed by forward kinematics from
``RobotState.q`` with the Pinocchio model of :mod:`pam.robot.dynamics`), ``arm/ee`` (the TCP
frame with its axes and the two fingers at the gripper's width) and ``arm/trail``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
import rerun as rr

from pam.sim import layout
from pam.sim.routine import ObjectSpec

FURNITURE = (200, 185, 160)
PERSON = (70, 110, 170)
ARM = (235, 235, 240)
FINGER = (60, 60, 60)


def log_static_desk(rec: rr.RecordingStream) -> None:
    """The desk, the storage shelf, the trash bin and the chair (static, once)."""
    top = layout.DESK_TOP
    boxes = {
        "world/desk": ((0.0, 0.0, top - layout.DESK_THICKNESS / 2), (*layout.DESK_HALF, layout.DESK_THICKNESS / 2), (150, 112, 75)),
        "world/storage": ((*layout.STORAGE.centre, layout.STORAGE.z / 2), (*layout.STORAGE.half, layout.STORAGE.z / 2), FURNITURE),
        "world/trash": ((*layout.TRASH.centre, layout.TRASH_RIM / 2), (layout.TRASH.half[0] + layout.TRASH_WALL[0],) * 2 + (layout.TRASH_RIM / 2,), (70, 70, 70)),
        "world/chair": ((layout.CHAIR_CENTRE[0], layout.CHAIR_CENTRE[1] + 0.05, 0.25), (0.22, 0.22, 0.25), (90, 90, 90)),
    }  # fmt: skip
    for path, (centre, half, color) in boxes.items():
        fill = "majorwireframe" if path == "world/trash" else "solid"
        rec.log(
            path,
            rr.Boxes3D(
                centers=[centre],
                half_sizes=[half],
                colors=[color],
                fill_mode=fill,
                labels=[path.split("/")[-1]],
                show_labels=False,
            ),
            static=True,
        )
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)


def _rgb(spec: ObjectSpec) -> tuple[int, int, int]:
    r, g, b = spec.color
    return (round(255 * r), round(255 * g), round(255 * b))


def object_archetype(
    spec: ObjectSpec | None, name: str, xyz: Sequence[float], quat_xyzw: Sequence[float]
) -> rr.AsComponents:
    """One object as its shape in its colour (a small grey box when the routine is unknown)."""
    q = rr.Quaternion(xyzw=list(quat_xyzw))
    if spec is not None and spec.shape == "cylinder":
        radius, half = spec.size[0], spec.size[1] if len(spec.size) > 1 else spec.size[0]
        return rr.Cylinders3D(
            lengths=[2 * half], radii=[radius], centers=[xyz], quaternions=[q],
            colors=[_rgb(spec)], labels=[name], show_labels=False, fill_mode="solid",
        )  # fmt: skip
    if spec is not None and spec.shape in ("box", "laptop"):
        half = tuple(spec.size) + (spec.size[-1],) * (3 - len(spec.size))
        return rr.Boxes3D(
            half_sizes=[half], centers=[xyz], quaternions=[q], colors=[_rgb(spec)],
            labels=[name], show_labels=False, fill_mode="solid",
        )  # fmt: skip
    if spec is not None and spec.shape == "sphere":
        return rr.Ellipsoids3D(
            half_sizes=[(spec.size[0],) * 3], centers=[xyz], colors=[_rgb(spec)],
            labels=[name], show_labels=False, fill_mode="solid",
        )  # fmt: skip
    return rr.Boxes3D(
        half_sizes=[(0.03, 0.03, 0.03)], centers=[xyz], quaternions=[q], colors=[(150, 150, 150)],
        labels=[name], show_labels=False, fill_mode="solid",
    )  # fmt: skip


def person_strips(posture: str, activity: str) -> list[list[layout.Vec3]]:
    """The mannequin as line strips (spine, arms, legs); empty when the person is absent."""
    pose = layout.DeskLayout(()).person(posture or "absent", activity, None)
    if not pose.visible:
        return []
    (sl, sr), (hl, hr), (kl, kr), (fl, fr) = pose.shoulders, pose.hands, pose.knees, pose.feet
    return [
        [pose.head, pose.neck, pose.pelvis],
        [hl, sl, sr, hr],
        [fl, kl, pose.pelvis, kr, fr],
    ]


@functools.cache
def _fr3():
    """The Pinocchio model on the desk's mount, its data and the links with meshes (lazy:
    pinocchio loads only once joint states arrive)."""
    import pinocchio as pin

    from pam.robot import description as desc
    from pam.robot.dynamics import build_model

    base = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, layout.ARM_YAW), np.array(layout.ROBOT_MOUNT))
    model = build_model(base)
    links = {
        n: lk
        for n, lk in desc.load().links.items()
        if model.existFrame(n) and (lk.mesh is not None or lk.boxes)
    }
    return model, model.createData(), links


class ArmView:
    """The FR3 in the 3D view: links from ``q`` when present, the TCP frame and the fingers."""

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec
        self._meshes_logged = False
        self._fingers: tuple[float, bool] | None = None

    def links(self, q: Sequence[float], finger: float) -> None:
        """Pose every link by forward kinematics (rad; ``finger`` is each finger's travel, m)."""
        import pinocchio as pin

        from pam.robot import description as desc

        model, data, links = _fr3()
        if not self._meshes_logged:
            self._log_meshes(links)
        qf = np.concatenate([np.asarray(q[: desc.ARM_DOF], float), [finger, finger]])
        pin.framesForwardKinematics(model, data, qf)
        for name in links:
            m = data.oMf[model.getFrameId(name)]
            self.rec.log(
                f"world/arm/fr3/{name}",
                rr.Transform3D(translation=m.translation, mat3x3=m.rotation),
            )

    def _log_meshes(self, links: dict) -> None:
        for name, link in links.items():
            path = f"world/arm/fr3/{name}/geometry"
            if link.mesh is not None:
                self.rec.log(path, rr.Asset3D(path=link.mesh, albedo_factor=ARM), static=True)
            elif link.boxes:
                self.rec.log(
                    path,
                    rr.Boxes3D(
                        centers=[b.xyz for b in link.boxes],
                        half_sizes=[tuple(s / 2 for s in b.size) for b in link.boxes],
                        rotation_axis_angles=[_rpy_axis_angle(b.rpy) for b in link.boxes],
                        colors=[FINGER],
                        fill_mode="solid",
                    ),
                    static=True,
                )
        self._meshes_logged = True

    def ee(
        self,
        xyz: Sequence[float],
        quat_xyzw: Sequence[float],
        width: float,
        alarm: bool,
        fingers: bool = True,
    ) -> None:
        """The TCP frame with its axes, and the fingers ``width`` m apart (red on e-stop/fault)."""
        self.rec.log(
            "world/arm/ee",
            rr.Transform3D(translation=list(xyz), quaternion=rr.Quaternion(xyzw=list(quat_xyzw))),
            rr.TransformAxes3D(axis_length=0.08),
        )
        # The fingers are the frame's children: sent again only when they open or close.
        if not fingers or self._fingers == (round(width, 4), alarm):
            return
        self._fingers = (round(width, 4), alarm)
        half = max(width, 0.0) / 2 + 0.005
        color = (220, 50, 50) if alarm else FINGER
        self.rec.log(
            "world/arm/ee/fingers",
            rr.Boxes3D(
                centers=[(0.0, -half, -0.02), (0.0, half, -0.02)],
                half_sizes=[(0.01, 0.005, 0.025)] * 2,
                colors=[color],
                fill_mode="solid",
            ),
        )


def _rpy_axis_angle(rpy: Sequence[float]) -> rr.RotationAxisAngle:
    """A URDF rpy as an axis-angle (through the rotation matrix)."""
    import pinocchio as pin

    aa = pin.log3(pin.utils.rpyToMatrix(*rpy))
    angle = float(np.linalg.norm(aa))
    axis = aa / angle if angle > 1e-9 else np.array([0.0, 0.0, 1.0])
    return rr.RotationAxisAngle(axis=axis, radians=angle)


def moved(a: Sequence[float] | None, b: Sequence[float], tol: float) -> bool:
    """Whether ``b`` differs from ``a`` by more than ``tol`` in any coordinate."""
    return (
        a is None
        or len(a) != len(b)
        or any(math.fabs(x - y) > tol for x, y in zip(a, b, strict=True))
    )
