"""``aerman campaign run | report | replay``: registered by :func:`add_campaign_commands`."""

from __future__ import annotations

import argparse
import sys
from typing import Any


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def add_campaign_commands(subparsers: Any) -> None:
    """Add ``campaign`` with its ``run``, ``report`` and ``replay`` commands to an
    ``argparse`` sub-parser set (``parser.add_subparsers(...)``)."""
    camp = subparsers.add_parser("campaign", help="Monte Carlo campaigns of closed-loop flights")
    sub = camp.add_subparsers(dest="campaign_command", required=True)
    run = sub.add_parser("run", help="fly every (sample, controller) run of a spec into DIR")
    run.add_argument("spec", help="campaign spec TOML (docs/campaigns.md)")
    run.add_argument("-o", "--out", required=True, metavar="DIR", help="results directory")
    run.add_argument(
        "--workers",
        type=_positive_int,
        metavar="N",
        help="local worker processes (default: CPU count); with --ray: CPUs of "
        "a cluster started here",
    )
    run.add_argument(
        "--ray",
        metavar="auto|ADDRESS",
        help="run on Ray: 'auto' joins a running cluster or starts one on "
        "loopback; ADDRESS (HOST:PORT or ray://HOST:PORT) joins that one",
    )
    run.add_argument(
        "--limit",
        type=_positive_int,
        metavar="K",
        help="only the first K samples (each with every controller)",
    )
    run.add_argument("--new", action="store_true", help="start DIR afresh (drops its runs)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(func=cmd_campaign_run)
    rep = sub.add_parser("report", help="survival, quantiles, paired ratios, sensitivities")
    rep.add_argument("dir", metavar="DIR", help="results directory")
    rep.add_argument("--no-figures", action="store_true", help="Markdown only")
    rep.set_defaults(func=cmd_campaign_report)
    rpl = sub.add_parser("replay", help="re-fly one run and write its time series")
    rpl.add_argument("dir", metavar="DIR", help="results directory")
    rpl.add_argument("sample", type=int, help="sample index")
    rpl.add_argument("--controller", metavar="NAME", help="default: every controller")
    rpl.add_argument("--no-figures", action="store_true", help="CSV only")
    rpl.set_defaults(func=cmd_campaign_replay)


def _fail(e: Exception) -> int:
    print(f"aerman: error: {e}", file=sys.stderr)
    return 2


def cmd_campaign_run(args: argparse.Namespace) -> int:
    from .runner import run_campaign
    from .spec import SpecError, read_spec
    from .storage import CampaignDirError

    try:
        spec = read_spec(args.spec)
        s = run_campaign(
            spec,
            args.out,
            workers=args.workers,
            ray_address=args.ray,
            limit=args.limit,
            new=args.new,
            progress=not args.no_progress,
        )
    except (SpecError, CampaignDirError) as e:
        return _fail(e)
    print(
        f"{s.done} runs flown, {s.skipped} already stored, {s.lost} lost, {s.errors} errors "
        f"({s.total} in the campaign), {s.wall_s:.1f} s -> {args.out}"
    )
    return 0


def cmd_campaign_report(args: argparse.Namespace) -> int:
    from .report import write_report
    from .storage import CampaignDirError

    try:
        path = write_report(args.dir, figures=not args.no_figures)
    except CampaignDirError as e:
        return _fail(e)
    print(f"report -> {path}")
    return 0


def cmd_campaign_replay(args: argparse.Namespace) -> int:
    from .replay import replay_run
    from .spec import SpecError
    from .storage import CampaignDirError

    try:
        res = replay_run(args.dir, args.sample, args.controller, figures=not args.no_figures)
    except (SpecError, CampaignDirError, ValueError) as e:
        return _fail(e)
    for r in res:
        same = {
            None: "not stored",
            True: "equal to the stored run",
            False: "DIFFERENT from the stored run",
        }[r.matches]
        print(
            f"sample {r.sample} {r.controller}: {r.status}, max|e_p| = "
            f"{r.metrics['max_e_p']:.4g} m ({same}) -> {r.csv}"
        )
    return 0 if all(r.matches is not False for r in res) else 1
