"""The executor service: config validation, health, reflection, `pam serve executor`."""

from __future__ import annotations

from pathlib import Path

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc
from pam_executor_service.config import ExecutorServiceConfig
from pam_executor_service.server import ExecutorServer

from pam.cli.main import main as pam_main

ON_BUS = {"world": "robot_sim", "arm": "bus"}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"addr": "localhost"}, "addr must be HOST:PORT"),
        ({"addr": "127.0.0.1:70000"}, "between 0 and 65535, got 70000"),
        ({"scenario": "senario_a"}, "did you mean 'scenario_a'?"),
        ({"policy": "lerobt"}, "did you mean 'lerobot'?"),
        ({"policy": "lerobot"}, "needs a checkpoint directory"),
        (
            {"policy": "lerobot", "checkpoint": Path("/no/such/dir")},
            "checkpoint directory not found",
        ),
        ({"checkpoint": Path(".")}, "goes with policy 'lerobot'"),
        ({"max_task_time": 0}, "max_task_time must be in (0, 3600] s, got 0"),
        ({"max_workers": 0}, "max_workers must be between 1 and 1024, got 0"),
        ({"arm": "buss"}, "did you mean 'bus'?"),
        ({"arm": "bus"}, "arm 'bus' drives robot_sim's arm: it needs world 'robot_sim'"),
        (
            {"world": "robot_sim", "policy": "lerobot", "checkpoint": Path(".")},
            "policy 'lerobot' on world 'robot_sim' needs arm 'bus' (robot_sim --arm physical)",
        ),
        ({"record_demos": Path("/tmp/new")}, "it needs world 'robot_sim', arm 'bus' and policy"),
        (
            {**ON_BUS, "record_demos": Path(".")},
            "record_demos directory already exists: '.'",
        ),
        (
            {
                **ON_BUS,
                "record_demos": Path("/tmp/x"),
                "policy": "lerobot",
                "checkpoint": Path("."),
            },
            "record_demos records the skill",
        ),
        ({"record_size": (8, 96)}, "record_size must be in 16..1024 per side, got 8x96"),
    ],
)
def test_bad_settings_are_refused_with_the_value(kwargs, message):
    with pytest.raises(ValueError) as info:
        ExecutorServiceConfig(**kwargs)
    assert message in str(info.value)


def test_the_server_reports_health_and_reflection():
    server = ExecutorServer(ExecutorServiceConfig(addr="127.0.0.1:0"))
    with server, grpc.insecure_channel(server.address) as channel:
        health = health_pb2_grpc.HealthStub(channel)
        for name in ("", "pam.v1.ExecutorService"):
            reply = health.Check(health_pb2.HealthCheckRequest(service=name), timeout=5)
            assert reply.status == health_pb2.HealthCheckResponse.SERVING
        stub = reflection_pb2_grpc.ServerReflectionStub(channel)
        request = reflection_pb2.ServerReflectionRequest(list_services="")
        reply = next(stub.ServerReflectionInfo(iter([request]), timeout=5))
        names = {s.name for s in reply.list_services_response.service}
        assert "pam.v1.ExecutorService" in names


def test_pam_serve_lists_the_executor(capsys):
    with pytest.raises(SystemExit):
        pam_main(["serve", "executor", "--help"])
    out = capsys.readouterr().out
    assert "--checkpoint DIR" in out and "standalone tabletop" in out


def test_pam_serve_executor_rejects_a_bad_setting(capsys):
    assert pam_main(["serve", "executor", "--policy", "lerobot"]) != 0
    assert "needs a checkpoint directory" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--record-size", "128"], "record size must look like WIDTHxHEIGHT"),
        (["--record-demos", "."], "record_demos records the skill driving robot_sim's arm"),
        (["--world", "robot_sim", "--policy", "lerobot", "--checkpoint", "."], "needs arm 'bus'"),
    ],
)
def test_bad_recording_and_lerobot_combinations_exit_2_with_one_line(capsys, args, message):
    assert pam_main(["serve", "executor", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err, err


def test_the_help_says_how_to_record_and_run_lerobot_on_the_bus(capsys):
    with pytest.raises(SystemExit):
        pam_main(["serve", "executor", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "--record-demos DIR" in out and "--record-size WxH" in out
    assert "--arm bus --policy lerobot --checkpoint" in out
