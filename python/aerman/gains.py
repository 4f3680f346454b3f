"""Certified gains: the :class:`Gains` result, its TOML file and firmware exports.

The public home of the gains-file API.  The code is
:mod:`aerman.synthesis.result` (inside the synthesis package, so that
:func:`load_gains` can run the certificate again and :func:`aerman.synthesize`
can return a :class:`Gains` without an import cycle: this module imports the
synthesis package, never the reverse).
"""

from __future__ import annotations

from .synthesis.result import (
    FORMAT,
    VERSION,
    Gains,
    GainsFileError,
    load_gains,
)

__all__ = ["FORMAT", "VERSION", "Gains", "GainsFileError", "load_gains"]
