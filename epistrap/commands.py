"""Thin command bodies for evaluate / calibrate / multirun / analyze (filled by their issues)."""

from __future__ import annotations

import sys


def _not_yet(name: str):
    print(f"epistrap {name}: not implemented yet, see README", file=sys.stderr)
    raise SystemExit(2)


def run_evaluate(cfg, run_dir):
    _not_yet("evaluate")


def run_calibrate(cfg, run_dir):
    _not_yet("calibrate")


def multirun(argv):
    _not_yet("multirun")


def analyze(argv):
    _not_yet("analyze")
