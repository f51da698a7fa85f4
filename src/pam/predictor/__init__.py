"""System 2, the task predictor: each tick, an Observation -> a task index or NO_ACT.

    from pam.predictor import make_predictor, decide, SafetyFilter
    predictor = make_predictor(catalog, memory, backend="vlm", vlm=VlmConfig(base_url=...))
    decision = decide(predictor, SafetyFilter(catalog), observation)

Backends implement ``TaskPredictor`` and see only what perception reports
(``pam.perception.Observation``). ``decide`` is the one decision step (backend, then the
hard safety rules) that the live loop, the evaluation and ``pam predict`` share;
``TickInputs`` the one window builder. The embedded backend's trigger matcher is
``pam.predictor.matcher`` (imported on demand, as it loads a sentence-embedding model).
"""

from pam.perception import Observation, SceneEvent
from pam.predictor.answer import ErrorCounts, parse_prediction
from pam.predictor.factory import BACKENDS, BASELINES, make_predictor
from pam.predictor.prediction import NO_ACT, WINDOW_SIZE, Prediction, TaskPredictor, error_kind
from pam.predictor.prompts import PREDICTION_SCHEMA, system_prompt, variant_of
from pam.predictor.safety import SafetyDecision, SafetyFilter, SceneFacts
from pam.predictor.step import Decision, decide
from pam.predictor.vlm import VlmPredictor
from pam.predictor.window import TickInputs
from pam.vlm import ERROR_KINDS, VlmConfig, extract_json_object

__all__ = [
    "BACKENDS",
    "BASELINES",
    "ERROR_KINDS",
    "NO_ACT",
    "PREDICTION_SCHEMA",
    "WINDOW_SIZE",
    "Decision",
    "ErrorCounts",
    "Observation",
    "Prediction",
    "SafetyDecision",
    "SafetyFilter",
    "SceneEvent",
    "SceneFacts",
    "TaskPredictor",
    "TickInputs",
    "VlmConfig",
    "VlmPredictor",
    "decide",
    "error_kind",
    "extract_json_object",
    "make_predictor",
    "parse_prediction",
    "system_prompt",
    "variant_of",
]
