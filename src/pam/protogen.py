"""Regenerate the committed protobuf and gRPC code from proto/pam/v1 (``make proto``).

The generated modules live in ``src/pam/v1`` so that the proto package ``pam.v1`` is also
the Python package ``pam.v1``. They are committed, so a service can be installed without
grpcio-tools; ``tests/test_protogen.py`` regenerates them and fails when they are stale.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PROTO_ROOT = ROOT / "proto"
OUT_ROOT = ROOT / "src"


def proto_files(proto_root: Path = PROTO_ROOT) -> list[Path]:
    return sorted((proto_root / "pam" / "v1").glob("*.proto"))


def generate(out_root: Path = OUT_ROOT, proto_root: Path = PROTO_ROOT) -> list[Path]:
    """Run protoc on every proto file; return the files written under out_root."""
    import grpc_tools
    from grpc_tools import protoc

    include = Path(grpc_tools.__file__).parent / "_proto"
    files = proto_files(proto_root)
    out_root.mkdir(parents=True, exist_ok=True)
    args = [
        "protoc",
        f"-I{proto_root}",
        f"-I{include}",
        f"--python_out={out_root}",
        f"--pyi_out={out_root}",
        f"--grpc_python_out={out_root}",
        *[str(f.relative_to(proto_root)) for f in files],
    ]
    rc = protoc.main(args)
    if rc != 0:
        raise RuntimeError(f"protoc failed with exit status {rc}")
    pkg = out_root / "pam" / "v1"
    (pkg / "__init__.py").write_text('"""Generated protobuf and gRPC code for proto/pam/v1."""\n')
    return sorted(p for p in pkg.iterdir() if p.suffix in {".py", ".pyi"})


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=OUT_ROOT, help="output root (default: src/)")
    args = parser.parse_args(argv)
    written = generate(args.out)
    print(f"generated {len(written)} files under {args.out / 'pam' / 'v1'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
