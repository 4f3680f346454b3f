"""A campaign on a real local Ray cluster gives the same rows as on local processes.

The cluster is started by the fixture on loopback with token authentication
(a fresh random token in a file named by RAY_AUTH_TOKEN_PATH, for the cluster
and this client alike; RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 keeps every socket
on 127.0.0.1) and stopped in the teardown. Ray is a test dependency: it is
imported, never skipped.
"""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

# read by Ray when it is imported: keep this client's node on loopback too
os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
import ray  # noqa: F401  (a missing Ray fails here)

from aerman.campaign import read_runs, read_spec, run_campaign
from test_campaign import PYTHON_DIR, base_spec, same_rows, write_spec

RAY = str(Path(sys.executable).with_name("ray"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _listeners() -> list[str]:
    """`ss -ltnp` lines of Ray's processes (empty if ss is missing)."""
    ss = shutil.which("ss")
    if ss is None:
        return []
    out = subprocess.run([ss, "-ltnp"], capture_output=True, text=True, check=False).stdout
    names = ("gcs_server", "raylet", "ray::", "plasma", "dashboard")
    return [ln for ln in out.splitlines() if any(n in ln for n in names)]


@pytest.fixture(scope="module")
def ray_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    tmp = tmp_path_factory.mktemp("ray")
    token = tmp / "token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    env = {"RAY_AUTH_TOKEN_PATH": str(token), "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
    saved = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    port = _free_port()
    # the cluster's workers import aerman from the same place as this test
    cenv = dict(os.environ, PYTHONPATH=str(PYTHON_DIR))
    try:
        subprocess.run(
            [
                RAY,
                "start",
                "--head",
                "--node-ip-address=127.0.0.1",
                f"--port={port}",
                "--num-cpus=2",
                "--include-dashboard=false",
                "--disable-usage-stats",
            ],
            env=cenv,
            check=True,
            capture_output=True,
            timeout=180,
        )
        yield f"127.0.0.1:{port}"
    finally:
        subprocess.run(
            [RAY, "stop", "--force"], env=cenv, check=False, capture_output=True, timeout=120
        )
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def test_ray_cluster_gives_the_local_rows(ray_cluster: str, tmp_path: Path) -> None:
    from aerman import load_model, synthesize

    gains = tmp_path / "gains.toml"
    synthesize(load_model(Path(base_spec()["model"]))).save(gains)
    spec = read_spec(write_spec(tmp_path / "s.toml", base_spec(gains=str(gains))))
    local = tmp_path / "local"
    run_campaign(spec, local, workers=2, progress=False)
    on_ray = tmp_path / "ray"
    s = run_campaign(spec, on_ray, ray_address=ray_cluster, progress=False)
    assert (s.done, s.errors) == (6, 0)
    a, b = read_runs(local), read_runs(on_ray)
    assert same_rows(a, b)
    assert all("@" in w for w in b.column("worker").to_pylist())  # ran in Ray workers
    # every socket of the cluster listens on loopback only
    lines = _listeners()
    assert lines or shutil.which("ss") is None  # ss sees the cluster's sockets
    assert all("127.0.0.1" in ln for ln in lines), lines
