"""Saved recordings: the batching a file sink wants, compaction after the run, chunk counts.

A live recording is written as it comes, in many small chunks; ``optimize`` rewrites the
file with ``rerun rrd optimize`` (rerun's own compaction, the blueprint kept) into few large
ones, which load faster and take less space (LZ4 over a large chunk of similar frames).
"""

from __future__ import annotations

import os
import subprocess
import sys
from datetime import timedelta
from pathlib import Path

import rerun as rr


def batcher(live: bool) -> rr.ChunkBatcherConfig:
    """Flush every 2 s into a file (fewer chunks); rerun's default when a viewer watches."""
    if live:
        return rr.ChunkBatcherConfig.DEFAULT()
    return rr.ChunkBatcherConfig(flush_tick=timedelta(seconds=2), flush_num_bytes=4 << 20)


def optimize(path: Path, timeout: float = 600.0) -> str | None:
    """Compact ``path`` in place; None when done, else why it was left as recorded."""
    out = path.with_name(path.name + ".optimized")
    cmd = [sys.executable, "-m", "rerun", "rrd", "optimize", str(path), "-o", str(out)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except (OSError, subprocess.TimeoutExpired) as exc:
        out.unlink(missing_ok=True)
        return f"rerun rrd optimize: {exc}"
    if proc.returncode != 0 or not out.exists():
        out.unlink(missing_ok=True)
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or [""]
        return f"rerun rrd optimize exited with {proc.returncode}: {tail[0]}"
    os.replace(out, path)
    return None


def chunk_count(path: Path) -> int:
    """Chunks of the recording store (what ``rerun rrd stats`` calls num_chunks_indexed)."""
    import rerun.chunk as rc

    return sum(1 for _ in rc.RrdReader(path).stream())
