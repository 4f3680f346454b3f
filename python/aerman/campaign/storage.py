"""A campaign's results directory: metadata and a Parquet dataset, one file per run.

Layout of ``DIR``::

    campaign.json    spec hash, seed hash, name, format version
    spec.json        the spec as parsed, with ``model`` (and ``gains``) pointing into DIR
    model.toml       byte copy of the nominal model file
    gains.toml       the gains every controller flies with
    runs/s0000007-exact.parquet   one row: sample 7 flown with controller "exact"

A run's file is written under a temporary name and renamed when complete, so
an interrupted campaign leaves only finished runs; its name is the
``(sample, controller)`` key, so a run can never be stored twice.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]

from .flight import METRICS
from .spec import CampaignSpec, read_spec, spec_from_dict

FORMAT = "aerman-campaign"
VERSION = 1
RUNS = "runs"
_META = ("campaign.json", "spec.json", "model.toml", "gains.toml")


class CampaignDirError(RuntimeError):
    """A results directory that does not fit the spec (or is not a campaign)."""


def param_column(name: str) -> str:
    """Column of a parameter's drawn value: ``p:uav.mass``."""
    return f"p:{name}"


def schema(spec: CampaignSpec) -> pa.Schema:
    fields = [
        pa.field("sample", pa.int64()),
        pa.field("controller", pa.string()),
        pa.field("seed", pa.int64()),
    ]
    fields += [pa.field(param_column(p.name), pa.float64()) for p in spec.parameters]
    fields += [pa.field(m, pa.bool_() if m == "survived" else pa.float64()) for m in METRICS]
    fields += [
        pa.field("status", pa.string()),
        pa.field("error", pa.string()),
        pa.field("wall_s", pa.float64()),
        pa.field("host", pa.string()),
        pa.field("worker", pa.string()),
    ]
    return pa.schema(fields, metadata={"spec_hash": spec.spec_hash})


def run_name(sample: int, controller: str) -> str:
    return f"s{sample:07d}-{controller}.parquet"


def parse_run_name(name: str) -> tuple[int, str] | None:
    if not (name.startswith("s") and name.endswith(".parquet")) or "-" not in name:
        return None
    idx, ctrl = name[1 : -len(".parquet")].split("-", 1)
    return (int(idx), ctrl) if idx.isdigit() else None


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def prepare(out: Path, spec: CampaignSpec, new: bool) -> bool:
    """Make ``out`` ready for ``spec``; True if it holds an earlier run of it (resume).

    A directory made for another spec is refused unless ``new`` (then its
    campaign files are removed and it starts afresh).
    """
    meta = out / "campaign.json"
    if out.exists() and not out.is_dir():
        raise CampaignDirError(f"{out}: exists and is not a directory")
    if meta.exists() and not new:
        info = json.loads(meta.read_text())
        if info.get("format") != FORMAT:
            raise CampaignDirError(f"{meta}: not an aerman campaign directory")
        if info.get("spec_hash") != spec.spec_hash:
            raise CampaignDirError(
                f"{out}: made with another spec (hash {str(info.get('spec_hash'))[:12]}..., "
                f"this one {spec.spec_hash[:12]}...); use --new to start it afresh"
            )
        return True
    if out.exists() and not meta.exists() and any(out.iterdir()) and not new:
        raise CampaignDirError(f"{out}: not empty and not a campaign directory; use --new")
    if new and out.exists():
        shutil.rmtree(out / RUNS, ignore_errors=True)
        for name in _META:
            (out / name).unlink(missing_ok=True)
    (out / RUNS).mkdir(parents=True, exist_ok=True)
    shutil.copyfile(spec.model_path, out / "model.toml")
    raw = dict(spec.raw, model="model.toml")
    if spec.gains_path is not None:
        shutil.copyfile(spec.gains_path, out / "gains.toml")
        raw["gains"] = "gains.toml"
    _write_atomic(out / "spec.json", json.dumps(raw, indent=1, sort_keys=True).encode())
    info = {
        "format": FORMAT,
        "version": VERSION,
        "name": spec.name,
        "spec_hash": spec.spec_hash,
        "seed_hash": spec.seed_hash,
        "source": spec.source,
    }
    _write_atomic(meta, json.dumps(info, indent=1).encode())
    return False


def load_spec(out: Path) -> CampaignSpec:
    """The spec a results directory was made with (from its own copies)."""
    path = out / "spec.json"
    if not path.exists():
        raise CampaignDirError(f"{out}: not a campaign directory (no spec.json)")
    spec = spec_from_dict(json.loads(path.read_text()), source=str(path), base_dir=out)
    info = json.loads((out / "campaign.json").read_text())
    if info.get("spec_hash") != spec.spec_hash:
        raise CampaignDirError(f"{out}: spec.json does not match campaign.json's hash")
    return spec


def finished(out: Path) -> set[tuple[int, str]]:
    """The ``(sample, controller)`` runs already stored."""
    runs = out / RUNS
    if not runs.is_dir():
        return set()
    return {k for f in os.listdir(runs) if (k := parse_run_name(f)) is not None}


def write_run(out: Path, spec: CampaignSpec, row: dict[str, Any]) -> None:
    """Store one finished run (atomically)."""
    table = pa.Table.from_pylist([row], schema=schema(spec))
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    _write_atomic(
        out / RUNS / run_name(int(row["sample"]), str(row["controller"])),
        sink.getvalue().to_pybytes(),
    )


def read_runs(out: Path, spec: CampaignSpec | None = None) -> pa.Table:
    """Every stored run as one table sorted by (sample, controller)."""
    spec = spec if spec is not None else load_spec(out)
    sch = schema(spec)
    files = sorted(f for f in os.listdir(out / RUNS) if parse_run_name(f) is not None)
    tables = [pq.read_table(out / RUNS / f, schema=sch) for f in files]
    table = pa.concat_tables(tables) if tables else sch.empty_table()
    return table.sort_by([("sample", "ascending"), ("controller", "ascending")])


__all__ = [
    "CampaignDirError",
    "finished",
    "load_spec",
    "param_column",
    "prepare",
    "read_runs",
    "read_spec",
    "schema",
    "write_run",
]
