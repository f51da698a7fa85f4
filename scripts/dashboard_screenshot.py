"""A screenshot of a dashboard recording as rerun's web viewer shows it (headless Chromium).

Not a test: it needs Chromium (Debian: ``apt-get install chromium``) and takes a minute.
It serves the .rrd with ``rerun --serve-web``, opens the viewer in headless Chromium with
WebGL on SwiftShader (``--use-gl=angle --use-angle=swiftshader``: plain ``--use-gl=swiftshader``
gives a blank page), lets it load, and saves a PNG through the DevTools protocol.

    python scripts/dashboard_screenshot.py runs/demo/stack/demo.rrd docs/dashboard.png
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_http(url: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            httpx.get(url, timeout=1.0)
            return
        except httpx.HTTPError:
            time.sleep(0.2)
    raise SystemExit(f"screenshot: {url} did not answer in {timeout:.0f} s")


async def capture(ws_url: str, wait_s: float, out: Path, width: int, height: int) -> None:
    import websockets

    async with websockets.connect(ws_url, max_size=64 << 20) as ws:
        n = 0

        async def call(method: str, **params):
            nonlocal n
            n += 1
            await ws.send(json.dumps({"id": n, "method": method, "params": params}))
            while True:
                msg = json.loads(await ws.recv())
                if msg.get("id") == n:
                    return msg.get("result", {})

        await call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )
        await asyncio.sleep(wait_s)
        shot = await call("Page.captureScreenshot", format="png")
        out.write_bytes(base64.b64decode(shot["data"]))


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("rrd", type=Path)
    p.add_argument("png", type=Path)
    p.add_argument("--wait", type=float, default=45.0, help="seconds to let the viewer load")
    p.add_argument("--size", default="1920x1080", help="window size (default %(default)s)")
    p.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    args = p.parse_args()
    if not args.rrd.is_file():
        print(f"screenshot: no such file {args.rrd}", file=sys.stderr)
        return 2
    width, height = (int(v) for v in args.size.split("x"))
    web, grpc, devtools = free_port(), free_port(), free_port()
    rerun = [sys.executable, "-m", "rerun", "--serve-web", str(args.rrd)]
    rerun += ["--web-viewer-port", str(web), "--port", str(grpc), "--renderer", "webgl"]
    # Own process groups: `python -m rerun` runs the rerun binary as a child, and Chromium
    # forks its renderers; stopping the group stops them all.
    server = subprocess.Popen(
        rerun, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    browser = None
    try:
        wait_http(f"http://127.0.0.1:{web}/", 60)
        url = f"http://127.0.0.1:{web}/?url=rerun%2Bhttp://127.0.0.1:{grpc}/proxy"
        browser = subprocess.Popen(
            [
                args.chromium, "--headless=new", "--no-sandbox", "--use-gl=angle",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
                f"--window-size={width},{height}", f"--remote-debugging-port={devtools}", url,
            ],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        wait_http(f"http://127.0.0.1:{devtools}/json/version", 60)
        pages = [t for t in httpx.get(f"http://127.0.0.1:{devtools}/json").json() if t["type"] == "page"]  # fmt: skip
        args.png.parent.mkdir(parents=True, exist_ok=True)
        asyncio.run(capture(pages[0]["webSocketDebuggerUrl"], args.wait, args.png, width, height))
    finally:
        for proc in (browser, server):
            if proc is not None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGTERM)
                proc.wait(10)
    print(f"screenshot: {args.png} ({args.png.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
