"""Monte Carlo campaigns: many closed-loop flights over uncertainty.

A campaign spec (TOML, :func:`read_spec`) names the nominal model, the
controllers to compare, a scenario and the uncertain parameters with their
laws; :func:`run_campaign` flies every (sample, controller) run on local
processes or on Ray into a Parquet dataset; :func:`report` summarises it and
:func:`replay` re-flies one run. Reference: ``docs/campaigns.md``.
"""

from .replay import replay
from .report import report
from .runner import Summary, run_campaign
from .sampling import perturbed_model, sample_seed, sample_values
from .spec import CampaignSpec, SpecError, read_spec, spec_from_dict
from .storage import CampaignDirError, read_runs

__all__ = [
    "CampaignDirError",
    "CampaignSpec",
    "SpecError",
    "Summary",
    "perturbed_model",
    "read_runs",
    "read_spec",
    "replay",
    "report",
    "run_campaign",
    "sample_seed",
    "sample_values",
    "spec_from_dict",
]
