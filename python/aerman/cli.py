"""The ``aerman`` command line."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

import numpy as np

DEFAULT_MODEL = "examples/paper_hexarm.toml"


def _fmt(v: np.ndarray) -> str:
    return np.array2string(np.asarray(v), precision=6, suppress_small=True, floatmode="fixed")


def _joint_vector(name: str, values: Sequence[float] | None, n: int) -> np.ndarray:
    if values is None:
        return np.zeros(n)
    if len(values) != n:
        raise SystemExit(f"aerman: error: --{name} needs {n} values (one per joint), got {len(values)}")
    return np.asarray(values, dtype=float)


def cmd_info(args: argparse.Namespace) -> int:
    from .model import ModelError, load_model

    try:
        model = load_model(args.model)
    except ModelError as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    n = model.n_links
    q = _joint_vector("q", args.q, n)
    qd = _joint_vector("qd", args.qd, n)
    qdd = _joint_vector("qdd", args.qdd, n)
    ip = model.inertia_params(q, qd, qdd)
    print(f"model       {model.name}  ({model.source}, sha256 {model.sha256[:12]})")
    print(f"links       {n}")
    print(f"m_b         {model.mass_uav:.6g} kg")
    print(f"m_man       {model.mass_arm:.6g} kg")
    print(f"m_s         {model.mass_total:.6g} kg")
    print(f"q           {_fmt(q)} rad")
    print(f"qd          {_fmt(qd)} rad/s")
    print(f"qdd         {_fmt(qdd)} rad/s^2")
    print("variable inertia parameters (Σ_B, about O):")
    print(f"  r_oc      {_fmt(ip.r_oc)} m")
    print(f"  r_oc_dot  {_fmt(ip.r_oc_dot)} m/s")
    print(f"  r_oc_ddot {_fmt(ip.r_oc_ddot)} m/s^2")
    print("  I_man     kg m^2")
    for row in ip.I_man:
        print(f"            {_fmt(row)}")
    print("  I_man_dot kg m^2/s")
    for row in ip.I_man_dot:
        print(f"            {_fmt(row)}")
    print("link CoMs ^B p_cj (m):")
    for j, p in enumerate(model.link_coms(q)):
        print(f"  link {j + 1}    {_fmt(p)}")
    return 0


def cmd_estimate(args: argparse.Namespace) -> int:
    from .estimate import replay, write_estimates
    from .logio import LogError, read_log
    from .metrics import format_table
    from .model import ModelError, load_model

    try:
        model = load_model(args.model)
        log = read_log(args.log, model.n_links)
    except (ModelError, LogError) as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    rep = replay(model, log, exact=args.exact)
    write_estimates(args.output, rep)
    form = "exact" if args.exact else "eq21"
    print(f"estimated {len(rep.t)} rows at dt = {log.dt:g} s ({form} form) -> {args.output}")
    for name, rows in rep.table(log).items():
        print()
        print(format_table(f"{name} vs measured (after the first 0.5 s)", rows))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="aerman",
        description="Aerial-manipulator model, disturbance estimator and controller.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="mass properties and variable inertia parameters at a pose")
    info.add_argument("model", nargs="?", default=DEFAULT_MODEL, help="model TOML file")
    info.add_argument("--q", type=float, nargs="+", help="joint angles, rad")
    info.add_argument("--qd", type=float, nargs="+", help="joint rates, rad/s")
    info.add_argument("--qdd", type=float, nargs="+", help="joint accelerations, rad/s^2")
    info.set_defaults(func=cmd_info)
    est = sub.add_parser("estimate", help="replay a flight log through the disturbance estimator")
    est.add_argument("model", help="model TOML file")
    est.add_argument("log", help="flight log CSV (columns in the README)")
    est.add_argument("-o", "--output", required=True, help="output CSV of F_hat and tau_hat")
    est.add_argument("--exact", action="store_true",
                     help="exact arm momentum instead of the paper's eq21 approximation")
    est.set_defaults(func=cmd_estimate)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
