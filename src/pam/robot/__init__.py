"""The simulated Franka Research 3: model, dynamics, control, safety and the pick-and-place skill.

- :mod:`pam.robot.description`: FR3 parameters (limits, armature) over the Panda URDF.
- :mod:`pam.robot.fr3`: the MuJoCo model; :func:`attach_fr3` mounts it in a scene spec.
- :mod:`pam.robot.dynamics`: the matching Pinocchio model.
- :mod:`pam.robot.controller`: the arm controller: 20 Hz targets, reflexes, the e-stop.
- :mod:`pam.robot.osc`: the torque laws (Deoxys' OSC, joint PD).
- :mod:`pam.robot.safety`: joint limits and the workspace box.
- :mod:`pam.robot.policy`: the System 1 policy interface (observation, action).
- :mod:`pam.robot.skill`: the embedded pick-and-place policy.
- :mod:`pam.robot.rollout`: the loop that runs a policy on the simulated arm.
- :mod:`pam.robot.scene`: a standalone test scene; :mod:`pam.robot.wire`: protobuf adapters.
"""

from pam.robot.controller import ArmController, ArmState, CommandResult, ControllerConfig
from pam.robot.fr3 import Fr3Names, attach_fr3, build_fr3_spec, set_home
from pam.robot.osc import OperationalSpaceLaw, OscGains, joint_torque
from pam.robot.policy import Action, Observation, Outcome, Policy
from pam.robot.pose import Pose, top_down
from pam.robot.rollout import ArmLoop
from pam.robot.safety import JointLimits, Workspace
from pam.robot.skill import PickPlaceSkill, PickPlaceTask, PlaceRegion, SkillConfig

__all__ = [
    "Action",
    "ArmController",
    "ArmLoop",
    "ArmState",
    "CommandResult",
    "ControllerConfig",
    "Fr3Names",
    "JointLimits",
    "Observation",
    "OperationalSpaceLaw",
    "OscGains",
    "Outcome",
    "PickPlaceSkill",
    "PickPlaceTask",
    "PlaceRegion",
    "Policy",
    "Pose",
    "SkillConfig",
    "Workspace",
    "attach_fr3",
    "build_fr3_spec",
    "joint_torque",
    "set_home",
    "top_down",
]
