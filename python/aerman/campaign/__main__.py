"""``python -m aerman.campaign run|report|replay ...`` (same as ``aerman campaign ...``)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .cli import add_campaign_commands


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m aerman.campaign")
    sub = p.add_subparsers(dest="command", required=True)
    add_campaign_commands(sub)
    args = p.parse_args(["campaign", *(sys.argv[1:] if argv is None else argv)])
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
