"""Seeds and parameter draws of a campaign's samples.

A sample's seed comes from the spec's ``seed_hash`` and the sample's index
alone: ``SeedSequence(entropy=int(seed_hash, 16), spawn_key=(index,))``, its
first 63 bits. The controller list, ``samples`` and ``--limit`` do not enter,
so every controller flies the same sample (paired comparisons) and sample 7
is the same sample in a 10-sample and a 10,000-sample campaign.
From the seed, ``SeedSequence([seed, 0])`` drives the parameter draws (in the
order of the parameter names) and ``SeedSequence([seed, 1])`` the sensor noise.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from ..model import Model
from .spec import CampaignSpec, Parameter, lookup, parse_path

_MASK63 = (1 << 63) - 1
MAX_REJECTIONS = 100_000


def sample_seed(seed_hash: str, index: int) -> int:
    """The seed of sample ``index`` (a non-negative 63-bit integer)."""
    ss = np.random.SeedSequence(entropy=int(seed_hash, 16), spawn_key=(int(index),))
    word = ss.generate_state(1, np.uint64)[0]
    return int(word) & _MASK63


def stream(seed: int, purpose: int) -> np.random.Generator:
    """The generator of one purpose (0: parameter draws, 1: sensor noise) of a sample."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(purpose)]))


def noise_seed(seed: int) -> int:
    """The plant's sensor-noise seed of a sample."""
    ss = np.random.SeedSequence([int(seed), 1])
    return int(ss.generate_state(1, np.uint64)[0]) & _MASK63


def draw(p: Parameter, rng: np.random.Generator) -> float:
    """One draw of ``p``'s law (normal: truncated to [low, high] by rejection)."""
    if p.dist == "uniform":
        return float(rng.uniform(p.low, p.high))
    if p.dist == "integer":
        return float(rng.integers(int(p.low), int(p.high), endpoint=True))
    if p.dist == "choice":
        return float(p.values[int(rng.integers(len(p.values)))])
    for _ in range(MAX_REJECTIONS):
        x = float(rng.normal(p.mean, p.std))
        if p.low <= x <= p.high:
            return x
    raise RuntimeError(
        f"parameters.{p.name}: no draw inside [low, high] after {MAX_REJECTIONS} tries"
    )


def sample_values(spec: CampaignSpec, index: int) -> tuple[int, dict[str, float]]:
    """``(seed, {parameter name: drawn value})`` of sample ``index``."""
    seed = sample_seed(spec.seed_hash, index)
    rng = stream(seed, 0)
    return seed, {p.name: draw(p, rng) for p in spec.parameters}


def _apply(node: Any, mode: str, x: float) -> Any:
    if isinstance(node, list):
        return [_apply(v, mode, x) for v in node]
    if mode == "scale":
        return float(node) * x
    if mode == "offset":
        return float(node) + x
    return x


def perturbed_model_dict(spec: CampaignSpec, values: dict[str, float]) -> dict[str, Any]:
    """A copy of the nominal model's TOML dict with the sampled model-file values set."""
    data = copy.deepcopy(spec.model_toml)
    for p in spec.parameters:
        if p.target != "model":
            continue
        toks = parse_path(p.name)
        parent: Any = lookup(data, _unparse(toks[:-1])) if len(toks) > 1 else data
        last = toks[-1]
        parent[last] = _apply(parent[last], p.mode, values[p.name])
    return data


def perturbed_model(spec: CampaignSpec, values: dict[str, float]) -> Model:
    """The plant's model of one sample, built (and validated) by the normal loader."""
    return Model(perturbed_model_dict(spec, values), source=f"{spec.model_path} (perturbed)")


def _unparse(toks: list[str | int]) -> str:
    out = ""
    for t in toks:
        if isinstance(t, int):
            out += f"[{t}]"
        else:
            out = f"{out}.{t}" if out else t
    return out
