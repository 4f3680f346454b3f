"""The ``aerman`` command line.

Over 400 lines: one parser and one thin handler per subcommand, each calling
the package; the campaign commands live in ``aerman.campaign.cli``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

DEFAULT_MODEL = "examples/paper_hexarm.toml"


def _fmt(v: np.ndarray) -> str:
    return np.array2string(np.asarray(v), precision=6, suppress_small=True, floatmode="fixed")


def _joint_vector(name: str, values: Sequence[float] | None, n: int) -> np.ndarray:
    if values is None:
        return np.zeros(n)
    if len(values) != n:
        raise SystemExit(
            f"aerman: error: --{name} needs {n} values (one per joint), got {len(values)}"
        )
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
    r_oc_ddot = ip.r_oc_ddot  # given, since qdd is always passed here
    print(f"  r_oc_ddot {'-' if r_oc_ddot is None else _fmt(r_oc_ddot)} m/s^2")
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
        log = read_log(args.log, model.n_links, model.n_rotors)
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


def cmd_identify(args: argparse.Namespace) -> int:
    from .identify import replay, report, write_identification
    from .logio import LogError, read_log
    from .model import ModelError, load_model

    try:
        model = load_model(args.model)
        log = read_log(args.log, model.n_links, model.n_rotors)
        ident = replay(model, log, link=args.link, baseline_time=args.baseline)
    except (ModelError, LogError, ValueError) as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    if args.output:
        write_identification(args.output, ident)
    dest = f" -> {args.output}" if args.output else ""
    print(f"identified over {len(ident.t)} rows at dt = {log.dt:g} s, link {ident.link}{dest}")
    print(report(ident))
    return 0


def _synth_values(name: str, values: Sequence[str] | None) -> str | float | list[float] | None:
    """'auto' / 'none' / one number / six numbers (x y z roll pitch yaw)."""
    if values is None:
        return "auto"
    if len(values) == 1 and values[0].lower() in ("auto", "none"):
        return None if values[0].lower() == "none" else "auto"
    try:
        nums = [float(v) for v in values]
    except ValueError:
        raise SystemExit(
            f"aerman: error: --{name}: expected 'auto', 'none', one number or six "
            f"numbers, got {' '.join(values)}"
        ) from None
    if len(nums) not in (1, 6):
        raise SystemExit(
            f"aerman: error: --{name}: expected one number or six "
            f"(x y z roll pitch yaw), got {len(nums)}"
        )
    return nums[0] if len(nums) == 1 else nums


def cmd_synth(args: argparse.Namespace) -> int:
    from .logio import write_text_atomic
    from .model import ModelError, load_model
    from .synthesis import AXES, SynthesisError, structure_groups, synthesize

    sigma: str | float = args.sigma
    try:
        sigma = float(args.sigma)
    except ValueError:
        pass
    damping = _synth_values("damping", args.damping)
    if isinstance(damping, list):
        raise SystemExit("aerman: error: --damping: expected one number, 'auto' or 'none'")
    try:
        model = load_model(args.model)
        g = synthesize(
            model,
            lam=args.lam,
            sigma=sigma,
            decay=_synth_values("decay", args.decay),
            radius=_synth_values("radius", args.radius),
            damping=damping,
            kmax=args.kmax,
            structure=args.structure,
            loop_rate=args.loop_rate,
            tau_rotor=args.tau,
            delay_steps=args.delay_steps,
            rule="whole-loop" if args.whole_loop else "default",
        )
        g.save(args.output)
        if args.header:
            write_text_atomic(Path(args.header), g.to_c_header())
        if args.rust:
            write_text_atomic(Path(args.rust), g.to_rust())
    except (ModelError, SynthesisError) as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    c = g.constraints
    poles = g.poles
    zeta = -poles.real / np.abs(poles)
    print(f"model       {model.name}  ({model.source}, sha256 {model.sha256[:12]})")
    print(f"structure   {c['structure']}   loop rate {c['loop_rate']:g} Hz")
    print(f"gamma       {g.gamma:.6g}   (H-inf norm Delta -> y: {g.hinf_norm:.6g}, certified)")
    how = (
        f"searched, {c['solves']} solves in [{c['lam_range'][0]:g}, {c['lam_range'][1]:g}]"
        if c["lam_search"] == "search"
        else "fixed"
    )
    print(f"lambda      {g.lam:.6g}   ({how})")
    print(f"sigma       {g.sigma:.6g}   ({c['sigma_source']})")
    print(f"max |K|     {g.max_abs_gain:.6g}")
    print(
        f"poles       max Re {poles.real.max():.4g}, max |s| {np.abs(poles).max():.4g}, "
        f"min damping {zeta.min():.3f}   (ZOH spectral radius "
        f"{g.certificate['zoh_spectral_radius']:.6f})"
    )
    if "radius" in c:
        print(f"disc        |s| <= {_fmt(np.array(c['radius']))}  ({' '.join(AXES)})")
    if "decay" in c:
        print(f"decay       Re s <= -{_fmt(np.array(c['decay']))}")
    if "damping" in c:
        print(f"damping     zeta >= {c['damping']:.4g}")
    if "kmax" in c:
        print(f"kmax        max |K_ij| <= {c['kmax']:g} ({c['kmax_method']})")
    if c["structure"] == "axis":
        print("axis gains  (u_i = k_p e_i + k_d e_i_dot)")
        for (idx, inp), name in zip(structure_groups("axis"), AXES, strict=True):
            kp, kd = g.K[inp[0], idx[0]], g.K[inp[0], idx[1]]
            print(f"  {name:<6}    k_p {kp:12.6g}   k_d {kd:12.6g}")
    mg, req = g.margins, g.margin_requirement
    if mg is not None and req is not None:
        if "radius_scale" in c:
            print(f"narrowed    disc x {_fmt(np.array(c['radius_scale']))}  (margin search)")
        print(
            f"margins     rotor lag tau = {1e3 * mg.tau_rotor:g} ms ({req.source}), "
            f"{mg.delay_steps} step(s) of delay, ZOH at {1e3 * mg.dt:g} ms; each loop broken "
            "at the plant input of its axis, the other loops closed"
        )
        print(
            f"            required: phase >= {req.phase_deg:g} deg, delay >= "
            f"{1e3 * req.delay_s:g} ms (met, certified)"
        )
        print("\n".join("  " + row for row in mg.table().splitlines()))
        # reality: the tilt loops with the horizontal loop, the arm and the
        # reference filters closed (reported, not required)
        from .synthesis.margins import MarginsError
        from .synthesis.wholeloop import controller_whole_loop

        if g.whole_loop is None:
            print(
                "whole tilt loop (x, y through the attitude, the arm at q = 0, the reference "
                "filters; reported, not required: docs/synthesis.md#whole-loop)"
            )
            try:
                wl = controller_whole_loop(model, g.K, mg.tau_rotor, mg.dt, mg.delay_steps)
                print("\n".join("  " + row for row in wl.table().splitlines()))
            except MarginsError as e:
                print(f"  {e}")
        else:  # a lagged model (or --whole-loop): required, met, stored
            opts = ", ".join(f"{k} = {v:g} s" for k, v in g.controller_options.items())
            rule = f"rule 'whole-loop', {opts}" if opts else "the default controller"
            print(
                f"whole tilt loop ({rule} as built: effective rotor lag "
                f"{1e3 * g.whole_loop.tau_rotor:g} ms, authority "
                f"{g.constraints['authority_ratio'][0]:g}, tilt integral "
                f"{g.constraints.get('tilt_integral', 0.0):g} x k_a k_da; required, met, stored; "
                "docs/synthesis.md#whole-loop)"
            )
            print("\n".join("  " + row for row in g.whole_loop.table().splitlines()))
    print(f"solve time  {g.solve_time:.3f} s")
    written = [args.output] + [x for x in (args.header, args.rust) if x]
    print(f"wrote       {', '.join(str(w) for w in written)}")
    return 0


def cmd_experiment(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .model import ModelError, load_model

    try:
        model = load_model(args.model)
    except ModelError as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    progress = not args.no_progress
    if args.which == "disturbance":
        from .experiments import disturbance

        duration = 50.0 if args.duration is None else args.duration
        rows = disturbance.run(
            model,
            out,
            duration=duration,
            noise=args.noise,
            fast_duration=min(30.0, duration),
            progress=progress,
        )
        print(f"Table 1 ({'noisy' if args.noise else 'clean'} sensors), {duration:g} s:")
        print(
            "case                 form                    quantity axis   "
            "MAPD%  maskedMAPD%   NRMSE"
        )
        for r in rows:
            print(f"{r[0]:<20} {r[1]:<23} {r[2]:<8} {r[3]:<4} {r[4]:7.2f} {r[5]:12.2f} {r[6]:8.4f}")
        print(
            f"wrote {out / 'experiment1_log.csv'}, {out / 'table1.md'}, {out / 'table1.csv'}, "
            f"{out / 'fig5_tau_dis.png'}"
        )
    elif args.which == "faults":
        from .experiments import faults

        duration = 15.0 if args.duration is None else args.duration
        _header, rows = faults.run(model, out, duration=duration, progress=progress)
        print(f"Faults, {2 * duration:g} s each (hover period 1 then 2):")
        print(
            f"{'fault':<24} {'variant':<7} done  max|e_p|  mean|ex|   mean|ey|   "
            "sat(s) x-ratio y-ratio"
        )
        for r in rows:
            print(
                f"{r[0]:<24} {r[1]:<7} {r[2]!s:<5} {r[3]:8.4f} {r[4]:10.3e} {r[5]:10.3e} "
                f"{r[7]:7.3f} {r[8]:7.3f} {r[9]:7.3f}"
            )
        print(f"wrote {out / 'faults.md'}, {out / 'faults.csv'}")
    elif args.which == "grasp":
        from .experiments import grasp

        table, targets, figs = grasp.run(
            model,
            out,
            quick=args.quick,
            duration=args.duration,
            realistic=args.realistic,
            progress=progress,
        )
        print(grasp.summary(table))
        stem = "grasp_realistic" if args.realistic else "grasp"
        for r in targets:
            print(
                f"targets {r[0]:g} kg, {r[1]}: mass {r[2]:.3g} %, CoM {r[3]:.3g} mm, "
                f"xy/oracle {r[4]:.3f}, xy/nominal {r[5]:.3f}: "
                + ("met" if r[6] == "yes" else "NOT met")
            )
        print(
            f"wrote {out / (stem + '.md')}, {out / (stem + '.csv')}, "
            f"{out / (stem + '_targets.md')}, {out / (stem + '_estimate.csv')}, "
            + ", ".join(str(f) for f in figs)
        )
    elif args.which == "reality":
        from .experiments import reality

        header, rows = reality.run(
            model, out, quick=args.quick, duration=args.duration, progress=progress
        )
        print(reality.summary(header, rows))
        print(f"wrote {out / 'reality.md'}, {out / 'reality.csv'}, {out / 'reality_tau.png'}")
    else:
        from .experiments import hover

        duration = 30.0 if args.duration is None else args.duration
        _header, rows = hover.run(
            model, out, duration=duration, noise=args.noise, progress=progress
        )
        print(
            f"Hover experiment ({'noisy' if args.noise else 'perfect'} sensing), "
            f"{duration:g} s per period:"
        )
        print(
            "period variant   mean|ex|   mean|ey|   mean|ez|  mean|eyaw|  sat(s)  x-ratio  y-ratio"
        )
        for r in rows:
            print(
                f"{r[0]:>6} {r[1]:<7} {r[2]:10.3e} {r[3]:10.3e} {r[4]:10.3e} {r[5]:10.3e} "
                f"{r[11]:7.3f} {r[12]:8.3f} {r[13]:8.3f}"
            )
        stem = "hover_noisy" if args.noise else "hover"
        print(
            f"wrote {out / (stem + '.md')}, {out / (stem + '.csv')}, figures fig9-fig12 and "
            f"{out / 'gains.toml'}"
        )
    return 0


def cmd_import_urdf(args: argparse.Namespace) -> int:
    """A self-contained model file (placements written out) from a URDF."""
    import tomllib

    from .logio import write_text_atomic
    from .model import Model, ModelError
    from .schema import read_toml
    from .urdf import UrdfError, read_urdf, to_toml

    try:
        platform = read_urdf(args.urdf, base_link=args.base_link)
        rotors = None
        if args.rotors is not None:
            data, _ = read_toml(args.rotors, ModelError, "rotors file")
            if not isinstance(data.get("rotors"), dict):
                raise ModelError(f"{args.rotors}: rotors: missing required table [rotors]")
            rotors = data["rotors"]
        text = to_toml(platform, rotors)
        if rotors is not None:  # a complete model: refuse it here rather than on load
            Model(tomllib.loads(text), source=str(args.output))
    except (UrdfError, ModelError, ValueError) as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    write_text_atomic(Path(args.output), text)
    note = "" if rotors is not None else " (no [rotors] table: add one before use)"
    print(f"wrote {args.output}: {platform.n} joints, m_s = {platform.mass_total:.6g} kg{note}")
    return 0


def cmd_px4_params(args: argparse.Namespace) -> int:
    """PX4's CA_ROTOR* parameters of a model, or a [rotors] table from them."""
    from . import px4
    from .logio import write_text_atomic
    from .model import ModelError, load_model

    try:
        if args.read is not None:
            if args.model is not None or args.max_speed is None:
                raise ValueError("--read takes no MODEL and needs --max-speed (rad/s)")
            src = Path(args.read)
            params = px4.parse_params(src.read_text(), str(src))
            table = px4.from_params(params, args.max_speed, args.min_speed, str(src))
            text = px4.rotors_toml(table, str(src))
        else:
            if args.model is None:
                raise ValueError("give MODEL.toml, or --read FILE.params")
            text = px4.to_params(load_model(args.model))
    except (ModelError, ValueError, OSError) as e:
        print(f"aerman: error: {e}", file=sys.stderr)
        return 2
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_text_atomic(Path(args.output), text)
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="aerman",
        description="Aerial-manipulator model, disturbance estimator and controller.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    from .campaign.cli import add_campaign_commands

    add_campaign_commands(sub)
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
    form = est.add_mutually_exclusive_group()
    form.add_argument(
        "--exact",
        dest="exact",
        action="store_true",
        default=True,
        help="exact arm momentum (the default)",
    )
    form.add_argument(
        "--eq21",
        dest="exact",
        action="store_false",
        help="the paper's eq21 approximation of the arm momentum instead of the exact form",
    )
    est.set_defaults(func=cmd_estimate)
    idn = sub.add_parser(
        "identify", help="replay a flight log through the payload estimator (docs/grasp.md)"
    )
    idn.add_argument("model", help="model TOML file")
    idn.add_argument("log", help="flight log CSV (the estimate format; ax ay az required)")
    idn.add_argument(
        "--link", type=int, default=None, help="1-based link holding the payload (default: last)"
    )
    idn.add_argument(
        "--baseline",
        type=float,
        default=0.0,
        metavar="S",
        help="seconds at the log's start flown without payload, taken as model error "
        "(docs/grasp.md; default 0 = off)",
    )
    idn.add_argument(
        "-o", "--output", default=None, help="CSV of the estimate over time (t, mass, CoM, stds)"
    )
    idn.set_defaults(func=cmd_identify)
    exp = sub.add_parser("experiment", help="the paper's experiments in MuJoCo")
    exp.add_argument(
        "which",
        choices=["hover", "disturbance", "faults", "reality", "grasp"],
        help="hover: control experiment (Fig. 9-12); disturbance: Table 1, Fig. 5; "
        "faults: the hover experiment under faults (docs/robustness.md); "
        "reality: the hover experiment in the realistic plant (docs/reality.md); "
        "grasp: an unknown payload grasped in flight (docs/grasp.md)",
    )
    exp.add_argument("--model", default=DEFAULT_MODEL, help="model TOML file")
    exp.add_argument("--out", default="out", help="output folder (default: out)")
    exp.add_argument("--noise", action="store_true", help="realistic sensor noise")
    exp.add_argument(
        "--duration",
        type=float,
        default=None,
        help="seconds per run (default: 50 disturbance, 30 per hover period, "
        "15 per period for faults, 30 per period for reality, 8 with --quick; "
        "grasp: 30 per flight, 20 with --quick)",
    )
    exp.add_argument(
        "--quick",
        action="store_true",
        help="reality: 8 s flights and a reduced sweep (a few minutes); grasp: 20 s flights",
    )
    exp.add_argument(
        "--realistic",
        action="store_true",
        help="grasp: fly the realistic plant of docs/reality.md (its default case)",
    )
    exp.add_argument("--no-progress", action="store_true", help="no progress bar")
    exp.set_defaults(func=cmd_experiment)
    syn = sub.add_parser("synth", help="certified H-infinity gain synthesis (Theorem II, Clarabel)")
    syn.add_argument("model", help="model TOML file")
    syn.add_argument("-o", "--output", required=True, help="gains TOML file to write")
    syn.add_argument("--lam", type=float, help="fixed lambda (default: searched)")
    syn.add_argument(
        "--sigma",
        default="bound",
        help="sigma of Theorem I: a number, 'bound' (sqrt(3) k2/m_s, default), "
        "'appendix' (sqrt(13) k2/m_s) or 'hover' (sampled k1, hover thrust)",
    )
    syn.add_argument(
        "--decay",
        nargs="+",
        metavar="A",
        help="decay rate(s), 1/s: one or six (x y z roll pitch yaw), 'auto', 'none'",
    )
    syn.add_argument(
        "--radius",
        nargs="+",
        metavar="R",
        help="pole disc radius(es), rad/s: one or six, 'auto', 'none'",
    )
    syn.add_argument(
        "--damping",
        nargs=1,
        metavar="ZETA",
        help="minimum damping ratio in (0, 1), 'auto' (1/sqrt 2) or 'none'",
    )
    syn.add_argument("--kmax", type=float, help="bound on max |K_ij|")
    syn.add_argument(
        "--structure",
        choices=("axis", "loop", "full"),
        default="axis",
        help="structure of K (default: axis, a PD law per axis)",
    )
    syn.add_argument(
        "--loop-rate",
        type=float,
        default=1000.0,
        help="controller rate in Hz for the sampled-loop check (default 1000)",
    )
    syn.add_argument(
        "--tau",
        type=float,
        default=None,
        help="rotor time constant in s the margins are required at (default: the model's "
        "rotors.time_constant; 0 = ideal rotors, designed for a nominal 30 ms)",
    )
    syn.add_argument(
        "--delay-steps",
        type=int,
        default=1,
        help="computation delay in control steps (default 1)",
    )
    syn.add_argument(
        "--whole-loop",
        action="store_true",
        help="opt-in rule for a lagged model: also meet the margins on the whole tilt loop, "
        "with the controller filters it stores; its 50 ms design is lost in the realistic "
        "hover, so it is not recommended (docs/synthesis.md#whole-loop-rule)",
    )
    syn.add_argument("--header", help="also write a C header with AERMAN_K[6][12]")
    syn.add_argument("--rust", help="also write a Rust const block with K: [[f64; 12]; 6]")
    syn.set_defaults(func=cmd_synth)
    imp = sub.add_parser(
        "import-urdf", help="write the self-contained model TOML of a URDF aerial manipulator"
    )
    imp.add_argument("urdf", help="URDF file (docs/platforms.md#urdf)")
    imp.add_argument("-o", "--output", required=True, help="model TOML file to write")
    imp.add_argument("--rotors", help="TOML file with a [rotors] table to copy in")
    imp.add_argument("--base-link", help="the UAV's base link (default: the URDF root)")
    imp.set_defaults(func=cmd_import_urdf)
    px = sub.add_parser(
        "px4-params", help="PX4's CA_ROTOR* parameters of a model, or a [rotors] table from them"
    )
    px.add_argument("model", nargs="?", help="model TOML file (docs/platforms.md#px4)")
    px.add_argument("--read", metavar="FILE.params", help="a PX4 parameter file to read")
    px.add_argument("--max-speed", type=float, help="with --read: rotor max_speed, rad/s")
    px.add_argument(
        "--min-speed", type=float, default=0.0, help="with --read: min_speed, rad/s (default 0)"
    )
    px.add_argument("-o", "--output", help="write here instead of printing")
    px.set_defaults(func=cmd_px4_params)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
