"""Rendering without a display and without MUJOCO_GL: ``pam`` picks the platform itself."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pam import opengl
from pam.day import load_day
from tests.sim.conftest import TINY_ROUTINE


def test_a_set_mujoco_gl_or_a_display_is_left_alone(monkeypatch) -> None:
    monkeypatch.setattr(opengl.sys, "platform", "linux")
    env = {"MUJOCO_GL": "glfw"}
    assert opengl.choose_platform(env) == "glfw" and env == {"MUJOCO_GL": "glfw"}
    for display in ({"DISPLAY": ":0"}, {"WAYLAND_DISPLAY": "wayland-0"}):
        env = dict(display)
        assert opengl.choose_platform(env) is None and env == display
    monkeypatch.setattr(opengl.sys, "platform", "darwin")
    assert opengl.choose_platform(env := {}) is None and env == {}


def test_headless_prefers_egl_then_osmesa(monkeypatch) -> None:
    monkeypatch.setattr(opengl.sys, "platform", "linux")
    present: set[str] = set()
    monkeypatch.setattr(opengl, "_loadable", lambda lib: lib in present)
    assert opengl.choose_platform(env := {}) is None and env == {}  # nothing to render with
    present.add("libOSMesa.so.8")
    assert opengl.choose_platform(env := {}) == "osmesa" and env == {"MUJOCO_GL": "osmesa"}
    present.add("libEGL.so.1")
    assert opengl.choose_platform(env := {}) == "egl" and env == {"MUJOCO_GL": "egl"}
    # MuJoCo refuses a platform other than PYOPENGL_PLATFORM, so that one is taken.
    env = {"PYOPENGL_PLATFORM": "osmesa"}
    assert opengl.choose_platform(env) == "osmesa"


def test_pam_sim_generate_renders_with_no_mujoco_gl_and_no_display(tmp_path: Path) -> None:
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")
    }
    if opengl.choose_platform(dict(env)) is None:
        pytest.skip("neither EGL nor OSMesa is installed here")
    routine = tmp_path / "tiny.yaml"
    routine.write_text(yaml.safe_dump(TINY_ROUTINE))
    out = tmp_path / "days"
    argv = ["sim", "generate", "--routine", str(routine), "--days", "1", "--out", str(out)]
    r = subprocess.run(
        [sys.executable, "-m", "pam.cli.main", *argv, "--width", "32", "--height", "24"],
        capture_output=True,
        text=True,
        timeout=120,
        env={**env, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert r.returncode == 0, r.stderr
    day = load_day(out / "day_01")  # checks every frame is there
    assert day.rendered and day.n_frames > 0
    assert day.frame_path(0).stat().st_size > 0


@pytest.mark.parametrize(
    "command",
    [
        ["sim", "generate"],
        ["sim", "trials"],
        ["eval"],
        ["demo"],
        ["serve", "robot_sim"],
    ],
)
def test_the_rendering_commands_say_so_in_their_help(command, capsys) -> None:
    from pam.cli.main import main

    with pytest.raises(SystemExit):
        main([*command, "--help"])
    assert "Renders headless by itself" in " ".join(capsys.readouterr().out.split())
