"""What the robot perceives: the only inputs System 2 ever gets (``pam.perception.model``).

A predictor, a reflector and every baseline receive these types and nothing else: scene
events (``SceneEvent``), the tracker's scene state (``SceneState``), frames, and the robot's
own dispatches and outcomes (``RobotOutcome``), per tick as an ``Observation`` and per day
as a ``DayObservation``. ``pam.perception.wire`` converts them to and from ``pam.v1``.
"""

from pam.perception.model import (
    ACTORS,
    ON_DESK,
    OUTCOMES,
    PLACES,
    POSTURES,
    WINDOW_SIZE,
    WINDOW_STRIDE_S,
    DayObservation,
    ObjectSeen,
    Observation,
    RobotOutcome,
    SceneEvent,
    SceneState,
)

__all__ = [
    "ACTORS",
    "ON_DESK",
    "OUTCOMES",
    "PLACES",
    "POSTURES",
    "WINDOW_SIZE",
    "WINDOW_STRIDE_S",
    "DayObservation",
    "ObjectSeen",
    "Observation",
    "RobotOutcome",
    "SceneEvent",
    "SceneState",
]
