"""The campaign spec: a TOML file read and validated completely before anything flies.

Every refusal raises :class:`SpecError` naming the file and the field
(``parameters."uav.mass".low``). The schema is in ``docs/campaigns.md``.

Two hashes identify a spec. :attr:`CampaignSpec.spec_hash` covers everything
(the parsed spec and the nominal model file's bytes): a results directory made
with one spec refuses another. :attr:`CampaignSpec.seed_hash` leaves out the
controller list, ``samples`` and ``metrics`` (which change neither the
sampled values nor the flights), so a sample's seed depends on the spec's
physics and the sample's index alone.

The module is long (about 500 lines) because it is the whole schema: every
field's check sits next to the message that names it.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..baseline.hover import GAIN_SETS
from ..model import Model, ModelError

#: Arm motions of the scenario (``aerman.trajectories``): the hover
#: experiment's period 1 / period 2, both in sequence, or the joints held.
ARM_MOTIONS = ("period1", "period2", "hover", "hold")
#: Controller kinds: aerman's controller, or the PX4-style cascade
#: ``aerman.Baseline`` (docs/baseline.md).
CONTROLLER_KINDS = ("aerman", "baseline")
#: The baseline's gain sets (docs/campaigns.md#controllers), those of
#: :func:`aerman.baseline.published_gains`: ``auto`` picks ``realistic`` when
#: the nominal model gives a rotor time constant, else ``tuned``.
BASELINE_GAINS = GAIN_SETS
_AERMAN_ONLY = (
    "compensate",
    "reject_unmodelled",
    "max_tilt",
    "derivative_tau",
    "accel_tau",
    "max_position_error",
)
COMPENSATE = ("off", "eq21", "exact")
DISTRIBUTIONS = ("uniform", "normal", "choice", "integer")
MODES = ("absolute", "scale", "offset")

#: Scenario keys that a parameter may also name (kind: number or integer).
SCENARIO_KEYS: dict[str, str] = {
    "payload.mass": "number",
    "payload.time": "number",
    "sensors.noise": "number",
    "sensors.latency_steps": "integer",
    "sensors.seed": "integer",
    "setpoint.step_time": "number",
    "setpoint.step_x": "number",
    "setpoint.step_y": "number",
    "setpoint.step_z": "number",
}

_TOP = {
    "model",
    "samples",
    "duration",
    "dt",
    "gains",
    "scenario",
    "metrics",
    "controllers",
    "parameters",
    "name",
}
_SCENARIO = {"arm", "setpoint", "payload", "sensors"}
_SETPOINT = {"position", "step_time", "step_x", "step_y", "step_z"}
_PAYLOAD = {"mass", "time"}
_SENSORS = {"noise", "latency_steps", "seed"}
_METRICS = {"skip", "settle_band", "loss_radius", "stop_on_loss"}
_CONTROLLER = {
    "name",
    "kind",
    "gains",
    "compensate",
    "reject_unmodelled",
    "max_tilt",
    "derivative_tau",
    "accel_tau",
    "max_position_error",
}
_DIST_KEYS = {
    "uniform": {"dist", "low", "high", "mode"},
    "normal": {"dist", "mean", "std", "low", "high", "mode"},
    "choice": {"dist", "values", "mode"},
    "integer": {"dist", "low", "high", "mode"},
}
_PATH_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")


class SpecError(ValueError):
    """A campaign spec refused: the message names the file and the field."""


@dataclass(frozen=True)
class ControllerSpec:
    """One controller to compare: aerman's with compensation off / eq21 / exact,
    or the baseline (``kind = "baseline"``, ``options = {"gains": set}``)."""

    name: str
    kind: str = "aerman"
    compensate: str = "exact"
    options: dict[str, Any] = field(default_factory=dict)  # extra Controller keyword args


@dataclass(frozen=True)
class Parameter:
    """An uncertain parameter: a model-file path or a scenario key and its law.

    ``mode``: ``absolute`` (the draw is the value), ``scale`` (nominal × draw)
    or ``offset`` (nominal + draw); scenario keys are always absolute.
    """

    name: str
    target: str  # "model" or "scenario"
    dist: str
    mode: str = "absolute"
    low: float = 0.0
    high: float = 0.0
    mean: float = 0.0
    std: float = 0.0
    values: tuple[float, ...] = ()
    integer: bool = False


@dataclass(frozen=True)
class Scenario:
    """The fixed flight conditions (a parameter of the same key overrides one)."""

    arm: str = "period1"
    setpoint: tuple[float, float, float] = (0.0, 0.0, 0.0)  # NED, m
    step_time: float = -1.0  # s; < 0: no set-point step
    step: tuple[float, float, float] = (0.0, 0.0, 0.0)  # NED offset of the step, m
    payload_mass: float = 0.0  # kg, at the arm's tip
    payload_time: float = 0.0  # s; 0: carried from the start
    noise: float = 0.0  # level × the hover experiment's sensor noise; 0: perfect sensing
    latency_steps: int = 0  # measurement delay, control periods
    sensor_seed: int = -1  # < 0: derived from the sample's seed


@dataclass(frozen=True)
class Metrics:
    """How the metrics are taken (definitions in ``docs/campaigns.md``)."""

    skip: float = 0.0  # s left out of the mean / max statistics
    settle_band: float = 0.05  # m
    loss_radius: float = 0.5  # m: airborne means |p − p_d| < loss_radius throughout
    stop_on_loss: bool = True


@dataclass(frozen=True)
class CampaignSpec:
    source: str
    base_dir: Path
    name: str
    model_path: Path
    model_toml: dict[str, Any]
    model_sha256: str
    samples: int
    duration: float
    dt: float
    gains_path: Path | None
    scenario: Scenario
    metrics: Metrics
    controllers: tuple[ControllerSpec, ...]
    parameters: tuple[Parameter, ...]
    raw: dict[str, Any]
    spec_hash: str
    seed_hash: str

    def controller(self, name: str) -> ControllerSpec:
        for c in self.controllers:
            if c.name == name:
                return c
        raise SpecError(f"{self.source}: controllers: no controller named {name!r}")

    def nominal_model(self) -> Model:
        return Model(
            copy.deepcopy(self.model_toml), source=str(self.model_path), sha256=self.model_sha256
        )


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, fld: str, msg: str) -> SpecError:
        return SpecError(f"{self.source}: {fld}: {msg}")

    def table(self, value: Any, fld: str, keys: set[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(fld, f"expected a table, got {type(value).__name__}")
        for k in value:
            if k not in keys:
                raise self.fail(_join(fld, k), f"unknown key (allowed: {', '.join(sorted(keys))})")
        return value

    def number(
        self, value: Any, fld: str, *, positive: bool = False, nonneg: bool = False
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(fld, f"expected a number, got {type(value).__name__}")
        x = float(value)
        if not math.isfinite(x):
            raise self.fail(fld, f"must be finite, got {value!r}")
        if positive and not x > 0.0:
            raise self.fail(fld, f"must be positive, got {value!r}")
        if nonneg and x < 0.0:
            raise self.fail(fld, f"must be non-negative, got {value!r}")
        return x

    def integer(self, value: Any, fld: str, *, minimum: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(fld, f"expected an integer, got {type(value).__name__}")
        if minimum is not None and value < minimum:
            raise self.fail(fld, f"must be >= {minimum}, got {value}")
        return value

    def string(self, value: Any, fld: str, choices: tuple[str, ...] | None = None) -> str:
        if not isinstance(value, str):
            raise self.fail(fld, f"expected a string, got {type(value).__name__}")
        if choices is not None and value not in choices:
            raise self.fail(fld, f"expected one of {', '.join(choices)}, got {value!r}")
        return value

    def boolean(self, value: Any, fld: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(fld, f"expected true or false, got {type(value).__name__}")
        return value

    def vector3(self, value: Any, fld: str) -> tuple[float, float, float]:
        if not isinstance(value, list) or len(value) != 3:
            raise self.fail(fld, "expected an array of 3 numbers")
        x, y, z = (self.number(v, f"{fld}[{i}]") for i, v in enumerate(value))
        return x, y, z


def _join(prefix: str, key: str) -> str:
    q = key if _NAME.match(key) and "." not in key else json.dumps(key)
    return f"{prefix}.{q}" if prefix else q


def parse_path(path: str) -> list[str | int]:
    """``arm.links[1].com[2]`` -> ``["arm", "links", 1, "com", 2]``; ValueError if malformed."""
    out: list[str | int] = []
    for part in path.split("."):
        m = _PATH_TOKEN.fullmatch(part)
        if m is None:
            raise ValueError(f"malformed path component {part!r}")
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def lookup(data: Any, path: str) -> Any:
    """The value at ``path`` in a model's TOML dict; KeyError naming the missing part."""
    node = data
    done = ""
    for tok in parse_path(path):
        if isinstance(tok, int):
            if not isinstance(node, list) or tok >= len(node):
                raise KeyError(f"{done}[{tok}] does not exist")
            node = node[tok]
            done = f"{done}[{tok}]"
        else:
            if not isinstance(node, Mapping) or tok not in node:
                raise KeyError(f"{_join(done, tok) if done else tok} does not exist")
            node = node[tok]
            done = f"{done}.{tok}" if done else tok
    return node


def _numbers_only(v: Any) -> bool:
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    return isinstance(v, list) and bool(v) and all(_numbers_only(x) for x in v)


def _normal_mass(mean: float, std: float, low: float, high: float) -> float:
    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf((x - mean) / (std * math.sqrt(2.0))))

    return cdf(high) - cdf(low)


def _parameter(rd: _Reader, name: str, raw: Any, model_toml: dict[str, Any]) -> Parameter:
    fld = _join("parameters", name)
    if not isinstance(raw, Mapping):
        raise rd.fail(fld, f"expected a table, got {type(raw).__name__}")
    dist = rd.string(raw.get("dist"), _join(fld, "dist"), DISTRIBUTIONS) if "dist" in raw else None
    if dist is None:
        raise rd.fail(_join(fld, "dist"), f"missing required field ({', '.join(DISTRIBUTIONS)})")
    rd.table(raw, fld, _DIST_KEYS[dist])
    mode = rd.string(raw.get("mode", "absolute"), _join(fld, "mode"), MODES)
    if name in SCENARIO_KEYS:
        target = "scenario"
        integer = SCENARIO_KEYS[name] == "integer"
        if mode != "absolute":
            raise rd.fail(_join(fld, "mode"), "a scenario key takes absolute values only")
    else:
        target = "model"
        try:
            parse_path(name)
            nominal = lookup(model_toml, name)
        except (ValueError, KeyError) as e:
            keys = ", ".join(sorted(SCENARIO_KEYS))
            raise rd.fail(
                fld, f"not a scenario key ({keys}) nor a path in the model file: {e.args[0]}"
            ) from None
        if not _numbers_only(nominal):
            raise rd.fail(fld, "the model-file path does not hold a number or an array of numbers")
        if not isinstance(nominal, (int, float)) and mode != "scale":
            raise rd.fail(
                _join(fld, "mode"), 'a path to an array can only be scaled (mode = "scale")'
            )
        integer = False
    if dist == "integer":
        integer = True
    if dist == "choice":
        vals = raw.get("values")
        vf = _join(fld, "values")
        if not isinstance(vals, list) or not vals:
            raise rd.fail(vf, "expected a non-empty array of numbers")
        if integer:
            values = tuple(float(rd.integer(v, f"{vf}[{i}]")) for i, v in enumerate(vals))
        else:
            values = tuple(rd.number(v, f"{vf}[{i}]") for i, v in enumerate(vals))
        return Parameter(name, target, dist, mode, values=values, integer=integer)
    for k in ("low", "high"):
        if k not in raw:
            raise rd.fail(_join(fld, k), "missing required field")
    if dist == "integer":
        low = float(rd.integer(raw["low"], _join(fld, "low")))
        high = float(rd.integer(raw["high"], _join(fld, "high")))
    else:
        low = rd.number(raw["low"], _join(fld, "low"))
        high = rd.number(raw["high"], _join(fld, "high"))
        if integer:
            raise rd.fail(_join(fld, "dist"), f"{name} is an integer: use integer or choice")
    if low > high or (dist != "integer" and low == high):
        raise rd.fail(_join(fld, "low"), f"low ({low:g}) must be less than high ({high:g})")
    if dist == "normal":
        for k in ("mean", "std"):
            if k not in raw:
                raise rd.fail(_join(fld, k), "missing required field")
        mean = rd.number(raw["mean"], _join(fld, "mean"))
        std = rd.number(raw["std"], _join(fld, "std"), positive=True)
        if _normal_mass(mean, std, low, high) < 1e-3:
            raise rd.fail(
                fld,
                "less than 0.1 % of the normal law lies in [low, high]: "
                "the rejection sampler would not end",
            )
        return Parameter(name, target, dist, mode, low, high, mean, std, integer=integer)
    return Parameter(name, target, dist, mode, low, high, integer=integer)


def _controllers(rd: _Reader, raw: Any) -> tuple[ControllerSpec, ...]:
    if not isinstance(raw, list) or not raw:
        raise rd.fail("controllers", "expected a non-empty array of tables [[controllers]]")
    out: list[ControllerSpec] = []
    for i, c in enumerate(raw):
        f = f"controllers[{i}]"
        c = rd.table(c, f, _CONTROLLER)
        if "name" not in c:
            raise rd.fail(f"{f}.name", "missing required field")
        name = rd.string(c["name"], f"{f}.name")
        if not _NAME.match(name):
            raise rd.fail(f"{f}.name", "use letters, digits and _ . + - only")
        if any(o.name == name for o in out):
            raise rd.fail(f"{f}.name", f"duplicate controller name {name!r}")
        kind = rd.string(c.get("kind", "aerman"), f"{f}.kind", CONTROLLER_KINDS)
        if kind == "baseline":
            for k in _AERMAN_ONLY:
                if k in c:
                    raise rd.fail(f"{f}.{k}", "an option of aerman's controller only")
            gains = rd.string(c.get("gains", "auto"), f"{f}.gains", BASELINE_GAINS)
            out.append(ControllerSpec(name, kind, "off", {"gains": gains}))
            continue
        if "gains" in c:
            raise rd.fail(f"{f}.gains", 'only the baseline takes a gain set (kind = "baseline")')
        comp = rd.string(c.get("compensate", "exact"), f"{f}.compensate", COMPENSATE)
        opts: dict[str, Any] = {}
        if "reject_unmodelled" in c:
            opts["reject_unmodelled"] = rd.boolean(c["reject_unmodelled"], f"{f}.reject_unmodelled")
        for k in ("max_tilt", "derivative_tau", "accel_tau", "max_position_error"):
            if k in c:
                opts[k] = rd.number(c[k], f"{f}.{k}", positive=True)
        out.append(ControllerSpec(name, kind, comp, opts))
    return tuple(out)


def _scenario(rd: _Reader, raw: Any, duration: float) -> Scenario:
    s = rd.table(raw, "scenario", _SCENARIO)
    arm = rd.string(s.get("arm", "period1"), "scenario.arm", ARM_MOTIONS)
    sp = rd.table(s.get("setpoint", {}), "scenario.setpoint", _SETPOINT)
    pos = rd.vector3(sp.get("position", [0.0, 0.0, 0.0]), "scenario.setpoint.position")
    step_time = rd.number(sp.get("step_time", -1.0), "scenario.setpoint.step_time")
    step = tuple(rd.number(sp.get(f"step_{a}", 0.0), f"scenario.setpoint.step_{a}") for a in "xyz")
    if step_time >= duration:
        raise rd.fail("scenario.setpoint.step_time", f"must be before the end ({duration:g} s)")
    pl = rd.table(s.get("payload", {}), "scenario.payload", _PAYLOAD)
    pm = rd.number(pl.get("mass", 0.0), "scenario.payload.mass", nonneg=True)
    pt = rd.number(pl.get("time", 0.0), "scenario.payload.time", nonneg=True)
    se = rd.table(s.get("sensors", {}), "scenario.sensors", _SENSORS)
    noise = rd.number(se.get("noise", 0.0), "scenario.sensors.noise", nonneg=True)
    lat = rd.integer(se.get("latency_steps", 0), "scenario.sensors.latency_steps", minimum=0)
    seed = rd.integer(se.get("seed", -1), "scenario.sensors.seed", minimum=-1)
    return Scenario(arm, pos, step_time, (step[0], step[1], step[2]), pm, pt, noise, lat, seed)


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def read_spec(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign spec file (schema in ``docs/campaigns.md``)."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except OSError as e:
        raise SpecError(f"{p}: cannot read campaign spec: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise SpecError(f"{p}: not UTF-8 text ({e.reason} at byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{p}: invalid TOML: {e}") from None
    return spec_from_dict(data, source=str(p), base_dir=p.resolve().parent)


def spec_from_dict(
    data: Mapping[str, Any], source: str = "<dict>", base_dir: Path | None = None
) -> CampaignSpec:
    """Validate a parsed spec; relative paths are taken from ``base_dir``."""
    rd = _Reader(source)
    base = base_dir if base_dir is not None else Path.cwd()
    top = rd.table(data, "", _TOP)
    for k in ("model", "samples", "duration", "controllers"):
        if k not in top:
            raise rd.fail(k, "missing required field")
    name = rd.string(top.get("name", Path(source).stem), "name")
    mp = Path(rd.string(top["model"], "model"))
    mp = mp if mp.is_absolute() else base / mp
    try:
        raw_model = mp.read_bytes()
        model_toml = tomllib.loads(raw_model.decode("utf-8"))
        Model(copy.deepcopy(model_toml), source=str(mp))
    except OSError as e:
        raise rd.fail("model", f"cannot read {mp}: {e.strerror or e}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, ModelError) as e:
        raise rd.fail("model", f"{mp} is not a valid model file: {e}") from None
    samples = rd.integer(top["samples"], "samples", minimum=1)
    duration = rd.number(top["duration"], "duration", positive=True)
    dt = rd.number(top.get("dt", 0.001), "dt", positive=True)
    if dt > 0.01:
        raise rd.fail("dt", f"the controller runs at 100 Hz or faster, got {dt:g} s")
    if duration < 10 * dt:
        raise rd.fail("duration", f"shorter than 10 control periods ({10 * dt:g} s)")
    gains_path: Path | None = None
    if "gains" in top:
        g = Path(rd.string(top["gains"], "gains"))
        gains_path = g if g.is_absolute() else base / g
        if not gains_path.is_file():
            raise rd.fail("gains", f"no such file: {gains_path}")
    scenario = _scenario(rd, top.get("scenario", {}), duration)
    n_links = len(model_toml.get("arm", {}).get("links", []))
    if scenario.arm != "hold" and n_links != 2:
        raise rd.fail(
            "scenario.arm",
            f'{scenario.arm!r} moves two joints; the model has {n_links} (use "hold")',
        )
    m = rd.table(top.get("metrics", {}), "metrics", _METRICS)
    metrics = Metrics(
        skip=rd.number(m.get("skip", 0.0), "metrics.skip", nonneg=True),
        settle_band=rd.number(m.get("settle_band", 0.05), "metrics.settle_band", positive=True),
        loss_radius=rd.number(m.get("loss_radius", 0.5), "metrics.loss_radius", positive=True),
        stop_on_loss=rd.boolean(m.get("stop_on_loss", True), "metrics.stop_on_loss"),
    )
    if metrics.skip >= duration:
        raise rd.fail("metrics.skip", f"must be shorter than the flight ({duration:g} s)")
    controllers = _controllers(rd, top["controllers"])
    praw = top.get("parameters", {})
    if not isinstance(praw, Mapping):
        raise rd.fail("parameters", f"expected a table, got {type(praw).__name__}")
    params = tuple(_parameter(rd, k, v, model_toml) for k, v in sorted(praw.items()))
    plain = json.loads(json.dumps(dict(data)))  # TOML -> JSON-able (no dates expected)
    model_sha = hashlib.sha256(raw_model).hexdigest()
    physics = {
        k: v for k, v in plain.items() if k not in ("controllers", "samples", "metrics", "name")
    }
    physics["model"] = model_sha
    if "gains" in physics:
        assert gains_path is not None
        physics["gains"] = hashlib.sha256(gains_path.read_bytes()).hexdigest()
    everything = dict(plain, model=model_sha, gains=physics.get("gains"))
    return CampaignSpec(
        source=source,
        base_dir=base,
        name=name,
        model_path=mp,
        model_toml=model_toml,
        model_sha256=model_sha,
        samples=samples,
        duration=duration,
        dt=dt,
        gains_path=gains_path,
        scenario=scenario,
        metrics=metrics,
        controllers=controllers,
        parameters=params,
        raw=plain,
        spec_hash=hashlib.sha256(_canonical(everything).encode()).hexdigest(),
        seed_hash=hashlib.sha256(_canonical(physics).encode()).hexdigest(),
    )
