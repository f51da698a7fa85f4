"""Pinocchio and MuJoCo describe the same FR3: kinematics, mass matrix, bias forces, limits."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from pam.robot import description as desc
from pam.robot.dynamics import Fr3Dynamics
from pam.robot.fr3 import attach_fr3, set_home

# Both libraries run the same recursive algorithms in double precision on the same
# parameters, so they agree to rounding: mass-matrix entries are O(1) kg m^2 and torques
# O(10-100) N m, hence 1e-10 relative to those scales still leaves 5 orders of headroom over
# the ~1e-14 seen, while any modelling difference (a missed armature of 0.074, a finger
# mass of 15 g, a 1 mm offset) shows up as 1e-5 or more.
TOL_M = 1e-10
TOL_TAU = 1e-9
TOL_J = 1e-10


@pytest.fixture(scope="module")
def rig():
    spec = mujoco.MjSpec()
    # A tilted, rotated mount checks that the base placement carries over to Pinocchio.
    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.array([0.1, -0.05, 0.7]), "xyz")
    spec.worldbody.add_site(name="robot_mount", pos=[0.3, -0.2, 0.75], quat=quat)
    names = attach_fr3(spec, mount="robot_mount", prefix="fr3/")
    model = spec.compile()
    data = mujoco.MjData(model)
    set_home(model, data, names)
    base = data.body(names.base_body)
    dyn = Fr3Dynamics(pin.SE3(base.xmat.reshape(3, 3).copy(), base.xpos.copy()))
    return model, data, names, dyn


def _random_states(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (
            rng.uniform(desc.Q_LOWER, desc.Q_UPPER),
            rng.uniform(-desc.DQ_LIMIT, desc.DQ_LIMIT),
            rng.uniform(0.0, desc.FINGER_TRAVEL),
        )


def _set(model, data, names, q, dq, finger):
    for i, j in enumerate(names.arm_joints):
        data.qpos[model.joint(j).qposadr[0]] = q[i]
        data.qvel[model.joint(j).dofadr[0]] = dq[i]
    for j in names.finger_joints:
        data.qpos[model.joint(j).qposadr[0]] = finger
        data.qvel[model.joint(j).dofadr[0]] = 0.0
    mujoco.mj_forward(model, data)


def test_joint_order_and_limits_match(rig):
    model, _, names, dyn = rig
    assert list(dyn.model.names)[1:] == [*desc.ARM_JOINTS, *desc.FINGER_JOINTS]
    for i, j in enumerate(names.arm_joints):
        jnt = model.joint(j)
        np.testing.assert_allclose(jnt.range, [desc.Q_LOWER[i], desc.Q_UPPER[i]])
        assert model.dof_armature[jnt.dofadr[0]] == pytest.approx(desc.ARMATURE[i])
    np.testing.assert_allclose(dyn.model.lowerPositionLimit[:7], desc.Q_LOWER)
    np.testing.assert_allclose(dyn.model.upperPositionLimit[:7], desc.Q_UPPER)
    np.testing.assert_allclose(dyn.model.velocityLimit[:7], desc.DQ_LIMIT)
    np.testing.assert_allclose(dyn.model.effortLimit[:7], desc.TAU_LIMIT)
    np.testing.assert_allclose(dyn.model.armature[:7], desc.ARMATURE)
    for i, a in enumerate(names.arm_actuators):
        np.testing.assert_allclose(
            model.actuator(a).ctrlrange, [-desc.TAU_LIMIT[i], desc.TAU_LIMIT[i]]
        )


def test_fr3_limits_are_franka_published_values():
    # franka_description robots/fr3/joint_limits.yaml (not the Panda's 2.8973 etc.)
    assert desc.Q_UPPER[0] == 2.7437 and desc.Q_LOWER[3] == -3.0421 and desc.Q_UPPER[5] == 4.5169
    assert list(desc.DQ_LIMIT) == [2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26]
    assert list(desc.TAU_LIMIT) == [87, 87, 87, 87, 12, 12, 12]


def test_mass_matrix_matches(rig):
    model, data, names, dyn = rig
    dofs = [model.joint(j).dofadr[0] for j in names.arm_joints]
    for q, dq, finger in _random_states(25, seed=1):
        _set(model, data, names, q, dq, finger)
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)  # MuJoCo 4 signature: (m, d, dst)
        terms = dyn.terms(q, dq, finger)
        err = np.abs(full[np.ix_(dofs, dofs)] - terms.mass).max()
        assert err < TOL_M, err


def test_gravity_and_bias_match(rig):
    model, data, names, dyn = rig
    dofs = [model.joint(j).dofadr[0] for j in names.arm_joints]
    for q, dq, finger in _random_states(25, seed=2):
        _set(model, data, names, q, np.zeros(7), finger)
        assert np.abs(data.qfrc_bias[dofs] - dyn.gravity(q, finger)).max() < TOL_TAU
        _set(model, data, names, q, dq, finger)
        assert np.abs(data.qfrc_bias[dofs] - dyn.terms(q, dq, finger).nle).max() < TOL_TAU


def test_tcp_pose_and_jacobian_match(rig):
    model, data, names, dyn = rig
    dofs = [model.joint(j).dofadr[0] for j in names.arm_joints]
    site = model.site(names.tcp_site).id
    for q, dq, finger in _random_states(25, seed=3):
        _set(model, data, names, q, dq, finger)
        jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jp, jr, site)
        terms = dyn.terms(q, dq, finger)
        assert np.abs(np.vstack([jp, jr])[:, dofs] - terms.jacobian).max() < TOL_J
        assert np.abs(data.site_xpos[site] - terms.tcp.translation).max() < 1e-12
        assert np.abs(data.site_xmat[site].reshape(3, 3) - terms.tcp.rotation).max() < 1e-12


def test_tcp_matches_franka_dh_at_zero():
    # FR3/Panda DH at q = 0 (ecosystem facts 5.2): flange at x = 0.088, z = 0.333 + 0.316
    # + 0.384 - 0.107 = 0.926; the TCP is 0.1034 further along the flange's -z (world).
    dyn = Fr3Dynamics()
    pose = dyn.tcp_pose(np.zeros(7))
    np.testing.assert_allclose(pose.translation, [0.088, 0.0, 0.926 - 0.1034], atol=1e-12)
