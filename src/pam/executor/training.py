"""A tiny ACT policy trained on recorded demonstrations, on the CPU, with plain torch.

This is the test path from demonstrations to a checkpoint the executor can load
(:class:`pam.executor.lerobot_policy.LeRobotPolicy`), not a recipe for a useful policy:
real fine-tuning (pi0.5 as in the paper) uses ``lerobot-train`` on the same dataset. The
checkpoint is what ``lerobot-train`` writes in ``pretrained_model/``: the config, the
weights and the pre/post processors with the dataset's normalisation stats.

Run ``python -m pam.executor.training --dataset DIR --out CKPT --steps 200``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from pam.executor.demos import REPO_ID, open_demos


@dataclass
class TrainReport:
    """Where the checkpoint went, the loss per step and the wall time of the steps (s)."""

    checkpoint: Path
    losses: list[float] = field(default_factory=list)
    seconds: float = 0.0


def train_tiny_act(
    dataset_root: str | Path,
    out_dir: str | Path,
    repo_id: str = REPO_ID,
    steps: int = 10,
    batch_size: int = 4,
    chunk_size: int = 10,
    seed: int = 0,
) -> TrainReport:
    """Train a small ACT (no pretrained backbone, 1+1 layers, 64 wide) for ``steps``
    optimiser steps on the dataset at ``dataset_root`` and save it to ``out_dir``."""
    import torch
    from lerobot.configs.types import FeatureType
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors
    from lerobot.utils.feature_utils import dataset_to_policy_features

    torch.manual_seed(seed)
    root = Path(dataset_root)
    meta = open_demos(root, repo_id).meta
    fps = meta.fps
    dataset = open_demos(
        root, repo_id, delta_timestamps={"action": [i / fps for i in range(chunk_size)]}
    )
    features = dataset_to_policy_features(meta.features)
    outputs = {k: f for k, f in features.items() if f.type is FeatureType.ACTION}
    inputs = {k: f for k, f in features.items() if k not in outputs}
    config = ACTConfig(
        input_features=inputs,
        output_features=outputs,
        pretrained_backbone_weights=None,  # no download: the backbone starts random
        dim_model=64,
        n_heads=2,
        dim_feedforward=128,
        n_encoder_layers=1,
        n_decoder_layers=1,
        chunk_size=chunk_size,
        n_action_steps=chunk_size,
        use_vae=False,
        device="cpu",
    )
    policy = ACTPolicy(config)
    pre, post = make_pre_post_processors(config, dataset_stats=meta.stats)
    loader = torch.utils.data.DataLoader(
        dataset, batch_size=batch_size, shuffle=True, generator=torch.Generator().manual_seed(seed)
    )
    optimiser = torch.optim.AdamW(policy.parameters(), lr=1e-4, weight_decay=1e-4)
    report = TrainReport(Path(out_dir))
    policy.train()
    start = time.perf_counter()
    batches = iter(loader)
    for _ in range(steps):
        try:
            batch = next(batches)
        except StopIteration:
            batches = iter(loader)
            batch = next(batches)
        loss, _ = policy.forward(pre(batch))
        optimiser.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(policy.parameters(), 1.0)
        optimiser.step()
        report.losses.append(float(loss.detach()))
    report.seconds = time.perf_counter() - start
    report.checkpoint.mkdir(parents=True, exist_ok=True)
    policy.save_pretrained(report.checkpoint)
    pre.save_pretrained(report.checkpoint)
    post.save_pretrained(report.checkpoint)
    return report


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pam.executor.training``: a tiny ACT on a recorded dataset, on the CPU."""
    p = argparse.ArgumentParser(prog="python -m pam.executor.training", description=main.__doc__)
    p.add_argument("--dataset", required=True, type=Path, help="LeRobotDataset root")
    p.add_argument("--out", required=True, type=Path, help="checkpoint directory to write")
    p.add_argument("--repo-id", default=REPO_ID)
    p.add_argument("--steps", type=int, default=10, help="optimiser steps")
    p.add_argument("--batch-size", type=int, default=4)
    args = p.parse_args(argv)
    if not (args.dataset / "meta" / "info.json").is_file():
        p.error(f"no LeRobotDataset at {str(args.dataset)!r} (meta/info.json is missing)")
    if args.steps < 1 or args.batch_size < 1:
        p.error(f"steps and batch size must be >= 1, got {args.steps} and {args.batch_size}")
    report = train_tiny_act(
        args.dataset, args.out, args.repo_id, steps=args.steps, batch_size=args.batch_size
    )
    print(
        f"trained {len(report.losses)} steps in {report.seconds:.1f} s (loss "
        f"{report.losses[0]:.3f} -> {report.losses[-1]:.3f}); checkpoint in {report.checkpoint}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
