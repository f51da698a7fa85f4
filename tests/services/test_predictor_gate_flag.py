"""`pam serve predictor --gate`: the flag reaches the config, and the service's predictor is gated."""

import threading

from pam_predictor_service.cli import config_from_args
from pam_predictor_service.service import PredictorService

from pam.cli.main import build_parser
from pam.predictor.embedded import EmbeddedPredictor
from pam.predictor.gate import GatedPredictor


def test_gate_flag_gates_the_service_predictor() -> None:
    parser = build_parser()
    gated = config_from_args(parser.parse_args(["serve", "predictor", "--gate"]))
    plain = config_from_args(parser.parse_args(["serve", "predictor"]))
    assert gated.gate and not plain.gate
    service = PredictorService(gated, threading.Event())
    assert isinstance(service.predictor, GatedPredictor)
    assert isinstance(service.predictor.inner, EmbeddedPredictor)
    assert isinstance(PredictorService(plain, threading.Event()).predictor, EmbeddedPredictor)
