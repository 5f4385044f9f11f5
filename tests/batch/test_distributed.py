"""The batch on Dask: a LocalCluster passed by address gives the local pool's outputs; the
shared-file-system check; an unreachable scheduler."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from photohair.batch import run
from photohair.batch.tasks import THUMBNAIL_NAME
from photohair.errors import BatchError
from photohair.io.atomic import MARKER_NAME, read_marker

from .conftest import small_copy

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'photohair[distributed]')")

#: Files that must be equal byte for byte (the exports and the thumbnail are deterministic;
#: summary.json holds timings and paths, compared without them).
DETERMINISTIC = ("hair.hair", "hair.guides.hair", "hair.ply", "hair.guides.ply", THUMBNAIL_NAME)


def _summary(path: Path) -> dict:
    s = json.loads(path.read_text())
    s.pop("timings_s")
    s.pop("files")
    return s


@pytest.mark.slow
def test_local_cluster_by_address_gives_the_pools_outputs(tmp_path):
    folder = tmp_path / "projects"
    small_copy("curly", folder)
    small_copy("short_straight", folder, seed=5)
    pool_out, dask_out = tmp_path / "pool", tmp_path / "dask"
    rows_pool = run([folder], pool_out, kind="build", workers=2, formats=["hair", "ply"],
                    as_frame=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as cluster:
        rows_dask = run([folder], dask_out, kind="build", scheduler=cluster.scheduler_address,
                        formats=["hair", "ply"], as_frame=False)
        # resumable on Dask too: a second run skips both
        again = run([folder], dask_out, kind="build", scheduler=cluster.scheduler_address,
                    formats=["hair", "ply"], as_frame=False)
    assert [r["status"] for r in rows_pool] == ["ok", "ok"]
    assert [r["status"] for r in rows_dask] == ["ok", "ok"]
    assert [r["status"] for r in again] == ["skipped", "skipped"]
    # the Dask tasks ran in the cluster's worker processes, not here
    import os

    assert all(not r["worker"].endswith(f":{os.getpid()}") for r in rows_dask)
    meta = json.loads((dask_out / "batch.json").read_text())
    assert meta["scheduler"] == cluster.scheduler_address and meta["workers"] == 2
    for name in ("curly", "short_straight"):
        for f in DETERMINISTIC:
            a, b = (pool_out / name / f).read_bytes(), (dask_out / name / f).read_bytes()
            assert a == b, f"{name}/{f} differs between the pool and Dask"
        assert _summary(pool_out / name / "summary.json") == _summary(dask_out / name / "summary.json")
        ma, mb = read_marker(pool_out / name), read_marker(dask_out / name)
        assert ma["project_sha256"] == mb["project_sha256"]
        assert {k: v["sha256"] for k, v in ma["files"].items() if k in DETERMINISTIC} == \
               {k: v["sha256"] for k, v in mb["files"].items() if k in DETERMINISTIC}
        for k in ("guides", "guides_converged", "guides_stable", "strands"):
            assert rows_pool[0 if name == "curly" else 1][k] == rows_dask[0 if name == "curly" else 1][k]


class _FakeClient:
    """A client whose second worker has the share mounted elsewhere (sees other paths)."""

    def __init__(self, elsewhere: Path, root: Path):
        self.elsewhere, self.root = elsewhere, root

    def run(self, fn, probe, token, out_dir, projects):
        moved = lambda p: p.replace(str(self.root), str(self.elsewhere))  # noqa: E731
        return {"tcp://10.0.0.1:4000": fn(probe, token, out_dir, projects),
                "tcp://10.0.0.2:4000": fn(moved(probe), token, moved(out_dir),
                                          [moved(p) for p in projects])}


def test_shared_filesystem_checked_up_front(tmp_path):
    from photohair.batch.distributed import check_shared_filesystem

    root = tmp_path / "share"
    out = root / "out"
    out.mkdir(parents=True)
    projects = [str(small_copy("curly", root / "projects"))]
    check_shared_filesystem(_FakeClient(root, root), out, projects)  # all see the same: fine
    elsewhere = tmp_path / "other_mount"
    elsewhere.mkdir()
    with pytest.raises(BatchError) as e:
        check_shared_filesystem(_FakeClient(elsewhere, root), out, projects)
    msg = str(e.value)
    assert "1 of the 2 Dask workers" in msg and "shared file system" in msg
    assert "tcp://10.0.0.2:4000" in msg and "tcp://10.0.0.1:4000" not in msg
    assert "cannot read the output folder's probe file" in msg
    assert "cannot see 1 of the 1 project files" in msg
    assert not [p for p in out.iterdir() if p.name.startswith(".photohair-batch-probe")]


def test_unreachable_scheduler_is_a_clear_error(tmp_path, monkeypatch):
    import socket

    from photohair.batch import distributed as dist

    monkeypatch.setattr(dist, "CONNECT_TIMEOUT_S", 2)
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    folder = tmp_path / "p"
    small_copy("curly", folder)
    with pytest.raises(BatchError, match=f"cannot connect to the Dask scheduler 'tcp://127.0.0.1:{port}'"):
        run([folder], tmp_path / "o", scheduler=f"tcp://127.0.0.1:{port}")
    assert not (tmp_path / "o" / "curly" / MARKER_NAME).exists()
