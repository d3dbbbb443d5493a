"""The stage layer: one module per DVC stage or tool, each `add_arguments` + `run`."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path


def add_paths(parser: argparse.ArgumentParser, paths: Mapping[str, str]) -> None:
    """Each `flag: help` of `paths` as a required path argument, after the `--store` and
    `--params` every training stage reads: paths are named in dvc.yaml, never defaulted."""
    for flag, text in {"--store": "the Parquet store", "--params": "params.yaml", **paths}.items():
        parser.add_argument(flag, type=Path, required=True, help=text)
