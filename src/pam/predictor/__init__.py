"""System 2, the task predictor: each tick, a window of frames/events -> a task index or NO_ACT.

    from pam.predictor import VlmPredictor, VlmConfig, Window, SafetyFilter, SceneFacts
    predictor = VlmPredictor(catalog, memory, VlmConfig(base_url="http://gpu:8000/v1"))
    decision = SafetyFilter(catalog).check(predictor.predict(window), facts)

Backends implement ``TaskPredictor``; ``SafetyFilter`` applies the hard rules to any of them.
The embedded backend's trigger matcher is ``pam.predictor.matcher`` (imported on demand, as
it loads a sentence-embedding model).
"""

from pam.predictor.answer import ERROR_KINDS, ErrorCounts, extract_json_object, parse_prediction
from pam.predictor.chat import ChatClient, ChatReply, ChatStats, VlmConfig
from pam.predictor.prediction import (
    NO_ACT,
    WINDOW_SIZE,
    Prediction,
    SceneEvent,
    TaskPredictor,
    Window,
    error_kind,
)
from pam.predictor.prompts import PREDICTION_SCHEMA, system_prompt, variant_of
from pam.predictor.safety import PLACES, SafetyDecision, SafetyFilter, SceneFacts
from pam.predictor.vlm import VlmPredictor

__all__ = [
    "ERROR_KINDS",
    "NO_ACT",
    "PLACES",
    "PREDICTION_SCHEMA",
    "WINDOW_SIZE",
    "ChatClient",
    "ChatReply",
    "ChatStats",
    "ErrorCounts",
    "Prediction",
    "SafetyDecision",
    "SafetyFilter",
    "SceneEvent",
    "SceneFacts",
    "TaskPredictor",
    "VlmConfig",
    "VlmPredictor",
    "Window",
    "error_kind",
    "extract_json_object",
    "parse_prediction",
    "system_prompt",
    "variant_of",
]
