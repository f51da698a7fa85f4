"""The committed generated code in src/pam/v1 must match proto/ (run `make proto`)."""

from pathlib import Path

from pam import protogen


def test_generated_code_is_not_stale(tmp_path: Path):
    protogen.generate(out_root=tmp_path)
    fresh = {p.name: p.read_bytes() for p in (tmp_path / "pam" / "v1").iterdir() if p.is_file()}
    committed_dir = protogen.OUT_ROOT / "pam" / "v1"
    committed = {p.name: p.read_bytes() for p in committed_dir.iterdir() if p.is_file()}
    stale = sorted(n for n in fresh if committed.get(n) != fresh[n])
    missing = sorted(set(fresh) - set(committed))
    assert not stale and not missing, f"stale generated code {stale or missing}: run `make proto`"


def test_every_service_is_importable():
    from pam.v1 import executor_pb2_grpc, memory_pb2_grpc

    assert hasattr(memory_pb2_grpc, "MemoryServiceStub")
    assert hasattr(executor_pb2_grpc, "ExecutorServiceStub")
