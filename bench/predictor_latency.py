"""Predictor tick latency without model inference (p50, p99), for both System 2 backends.

vlm: a full tick through the one decision step (``pam.predictor.decide``: user turn with
five side-by-side 1280x480 JPEG frames as base64 data URLs, JSON encoding, the HTTP round
trip, answer parsing, the safety filter) against a server that answers at once: an in-process httpx transport (client cost only) and the
OpenAI-compatible stub on loopback (client plus HTTP). The model's own time is excluded.

embedded: the trigger matcher with examples/memories/fsm_day5.yaml and 20 recent events
(captions from the shipped caption bank, with their structured fields), in steady state
(one new event per tick, the rest cached) and cold (20 new captions).

    HF_HUB_OFFLINE=1 .venv/bin/python bench/predictor_latency.py --ticks 300
"""

from __future__ import annotations

import argparse
import io
import json
import random
import sys
import time
from collections.abc import Callable
from pathlib import Path

import httpx
import numpy as np
from PIL import Image

from pam.memory import builtin_catalog, load
from pam.perception import ObjectSeen, Observation, SceneEvent, SceneState
from pam.predictor import SafetyFilter, decide
from pam.predictor.vlm import VlmPredictor
from pam.vlm import VlmConfig
from pam.vlm.images import side_by_side

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from fakes.openai_stub import OpenAIStub, Reply  # noqa: E402

ANSWER = {"observation": "The person pours cereal.", "reasoning": "Milk is next.", "task_index": 1}
OBJECTS = ("cereal", "milk", "bowl", "spoon", "laptop", "wet wipe")


def _pct(samples: list[float], q: float) -> float:
    s = sorted(samples)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def _report(name: str, samples: list[float]) -> None:
    ms = [x * 1000 for x in samples]
    print(f"{name:44s} n={len(ms):4d}  p50 {_pct(ms, 0.5):7.2f} ms  p99 {_pct(ms, 0.99):7.2f} ms")


def _timed(n: int, fn: Callable[[int], object], warmup: int = 5) -> list[float]:
    for i in range(warmup):
        fn(i)
    out = []
    for i in range(n):
        t = time.perf_counter()
        fn(i)
        out.append(time.perf_counter() - t)
    return out


def _camera_jpeg(rng: np.random.Generator) -> bytes:
    """A 640x480 camera-like JPEG (smooth gradient plus sensor noise), about 60-90 KB."""
    y, x = np.mgrid[0:480, 0:640]
    base = np.stack([x / 640 * 255, y / 480 * 255, np.full_like(x, 120)], axis=-1)
    img = np.clip(base + rng.normal(0, 12, base.shape), 0, 255).astype(np.uint8)
    out = io.BytesIO()
    Image.fromarray(img).save(out, format="JPEG", quality=85)
    return out.getvalue()


def bench_vlm(ticks: int) -> None:
    rng = np.random.default_rng(0)
    frames = tuple(side_by_side(_camera_jpeg(rng), _camera_jpeg(rng)) for _ in range(5))
    kb = sum(len(f) for f in frames) / 1024
    print(f"vlm window: 5 frames of 1280x480, {kb:.0f} KiB of JPEG")
    catalog = builtin_catalog("scenario_a")
    memory = load(ROOT / "examples" / "memories" / "fsm_day5.yaml")
    state = SceneState(
        t=100.0,
        posture="seated",
        holding=("cereal",),
        objects=(ObjectSeen("cereal", "hand", True), ObjectSeen("milk", "storage")),
    )
    window = Observation(t=100.0, frames=frames, state=state)
    safety = SafetyFilter(catalog)
    body = json.dumps(
        {
            "choices": [
                {
                    "message": {"role": "assistant", "content": json.dumps(ANSWER)},
                    "finish_reason": "stop",
                }
            ],
            "usage": {"prompt_tokens": 4000, "completion_tokens": 40},
        }
    ).encode()
    transport = httpx.MockTransport(lambda request: httpx.Response(200, content=body))
    with VlmPredictor(
        catalog, memory, VlmConfig(base_url="http://inproc/v1"), transport=transport
    ) as p:
        _report(
            "vlm tick, in-process transport",
            _timed(ticks, lambda i: decide(p, safety, window)),
        )
    with OpenAIStub(default=Reply.json(ANSWER), decode_images=False) as stub:
        stub.expect.model = None
        cfg = VlmConfig(base_url=stub.url)
        with VlmPredictor(catalog, memory, cfg) as p:
            _report(
                "vlm tick, loopback stub (HTTP)",
                _timed(ticks, lambda i: decide(p, safety, window)),
            )
            assert p.errors.errors == 0, p.errors.as_dict()


def _captions(n: int, seed: int) -> list[SceneEvent]:
    from pam.sim.captions import PERSON_KINDS, load_caption_bank

    bank = load_caption_bank("default")
    rng = random.Random(seed)
    out = []
    for i in range(n):
        kind, obj = rng.choice(PERSON_KINDS), rng.choice(OBJECTS)
        text = rng.choice(bank.templates[kind]).format(o=obj, t="bowl", dest="", carrying="")
        out.append(SceneEvent(float(i), text, kind, "person", (obj,)))
    return out


def bench_matcher(ticks: int) -> None:
    from pam.predictor.matcher import Embedder, TriggerMatcher, shared_model

    t = time.perf_counter()
    shared_model()
    print(f"matcher model load: {time.perf_counter() - t:.1f} s")
    memory = load(ROOT / "examples" / "memories" / "fsm_day5.yaml")
    t = time.perf_counter()
    matcher = TriggerMatcher(memory, embedder=Embedder(cache_size=100_000))
    n_cues = len(matcher._rule_cues) + len(matcher._trans_cues)
    print(
        f"matcher set_memory (fsm_day5: {n_cues} cues): {(time.perf_counter() - t) * 1000:.1f} ms"
    )
    stream = _captions(ticks + 40, seed=1)

    def steady(i: int) -> None:
        recent = stream[i : i + 20]  # the window slides by one caption per tick
        matcher.match_rules(recent)
        matcher.match_transitions(recent)

    cached = stream[:20]
    _report(
        "matcher tick, 20 captions, all cached",
        _timed(ticks, lambda i: (matcher.match_rules(cached), matcher.match_transitions(cached))),
    )
    _report("matcher tick, 20 captions, 1 new", _timed(ticks, steady, warmup=1))
    cold_stream = _captions(20 * (ticks + 2), seed=2)
    cold = TriggerMatcher(memory, embedder=Embedder(cache_size=100_000))

    def uncached(i: int) -> None:
        recent = [  # captions never seen before
            SceneEvent(e.t, f"{e.caption} ({i})", e.kind, e.actor, e.objects)
            for e in cold_stream[20 * i : 20 * i + 20]
        ]
        cold.match_rules(recent)
        cold.match_transitions(recent)

    _report("matcher tick, 20 captions, all new", _timed(min(ticks, 100), uncached, warmup=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=300, help="ticks per measurement")
    parser.add_argument("--skip-matcher", action="store_true", help="only the vlm backend")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads for the encoder")
    args = parser.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}")
    bench_vlm(args.ticks)
    if not args.skip_matcher:
        bench_matcher(args.ticks)


if __name__ == "__main__":
    main()
