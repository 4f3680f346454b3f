"""Monte Carlo campaigns: many closed-loop flights over uncertainty.

A campaign spec (TOML, :func:`read_spec`) names the nominal model, the
controllers to compare, a scenario and the uncertain parameters with their
laws; :func:`run_campaign` flies every (sample, controller) run on local
processes or on Ray into a Parquet dataset; :func:`write_report` summarises it and
:func:`replay_run` re-flies one run. Reference: ``docs/campaigns.md``.

Names are imported on first use, so that the command line can register the
``campaign`` commands without importing pyarrow or MuJoCo.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "CampaignDirError": "storage",
    "CampaignSpec": "spec",
    "SpecError": "spec",
    "Summary": "runner",
    "perturbed_model": "sampling",
    "read_runs": "storage",
    "read_spec": "spec",
    "replay_run": "replay",
    "write_report": "report",
    "run_campaign": "runner",
    "sample_seed": "sampling",
    "sample_values": "sampling",
    "spec_from_dict": "spec",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
