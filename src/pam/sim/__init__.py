"""The simulated desk: a person who lives a routine day after day, and datasets of those days.

Modules, by what they hold:

* ``routine``  - routine files (YAML, ``pam.routine/v1``): load, validate, plan a day.
* ``world``    - the world model (object places, person posture/activity/hands), plain Python.
* ``person``   - the seeded, closed-loop behaviour model that plays a day's plan.
* ``robot``    - ``RobotHand`` (grasp/release, refuses what the person holds) and ``ScriptedArm``.
* ``desk``     - ``DeskSim``: one day, stepped tick by tick; the API a closed-loop caller uses.
* ``captions`` - caption banks (how events are worded, as data) and the captioner.
* ``perception`` - the simulated perception module: event noise, the scene-state tracker.
* ``annotation`` - per-frame labels and task occurrences from the action log.
* ``layout``   - the one desk's geometry: places within the arm's reach, the person's pose.
* ``scene``    - the MuJoCo desk with the FR3 (MjSpec), headless rendering; ``kinematic_arm``
  poses the arm after the scripted gripper in rendered days.
* ``arm_scene``, ``arm_world``, ``trials``, ``sequences`` - the FR3 at the desk with physics:
  seeded trials per task and seeded sequences of tasks (``pam sim trials``).
* ``live_arm`` - the physical FR3 beside a running DeskSim day (robot_sim ``--arm physical``).
* ``generate`` - writing day folders (``pam.day``) for N days; the Table-2 report.
* ``contact_sheet`` - a PNG overview of a day.

Importing this package does not import MuJoCo; ``scene`` does.
"""

from pam.sim.desk import DayResult, DeskSim
from pam.sim.perception import Perception, PerceptionNoise
from pam.sim.robot import RobotReply
from pam.sim.routine import Routine, RoutineError, load_routine

__all__ = [
    "DayResult",
    "DeskSim",
    "Perception",
    "PerceptionNoise",
    "RobotReply",
    "Routine",
    "RoutineError",
    "load_routine",
]
