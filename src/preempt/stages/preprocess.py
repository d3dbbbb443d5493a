"""Stage `preprocess`: parse every attempt CSV of the fetched dataset into the columnar
store (attempts.parquet, samples.parquet), with contact index and detector summary.

Refuses (exit 1) any file not in the dataset's format, listing `file:line: problem`
exactly as `preempt validate` does. Reads params `data`.

Your own layout: `--experiment ROLE=FOLDER` (repeatable) names which folder under --raw
holds which experiment, instead of params `data.experiments` (the public dataset's three
folders). The roles are what the later stages read: `training` (attempts to train the
classifier on), `reactive` (episodes without preemption), `preemptive` (episodes with
it); give the ones you have. `preempt collect`'s output holds training and reactive:

  preempt preprocess --raw sim_data --params params.yaml --out my_store \\
      --experiment training=Twist-Training --experiment reactive=Twist-Reactive-Verification

Example:
  preempt preprocess --raw data/raw --params params.yaml --out data/store
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from dataclasses import replace
from pathlib import Path

from preempt import io, outpaths
from preempt.data.preprocess import Settings, build_store
from preempt.data.store import ATTEMPTS_FILE, META_FILE, SAMPLES_FILE, Store
from preempt.data.validate import ValidationError
from preempt.errors import UserError
from preempt.stages._defaults import PARAMS_HELP, params_or_defaults
from preempt.stages.validate import problem_line, summarized

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--raw",
        nargs="+",
        type=Path,
        required=True,
        help="dataset root(s) holding the experiment folders (a path given twice counts "
        "once); each experiment folder must be under exactly one",
    )
    parser.add_argument("--out", type=Path, required=True, help="the store folder to write")
    parser.add_argument("--params", type=Path, default=None, help=PARAMS_HELP)
    parser.add_argument(
        "--experiment",
        action="append",
        type=_role_folder,
        default=None,
        metavar="ROLE=FOLDER",
        help=f"an experiment of your own layout (repeatable; roles {', '.join(ROLES)}); "
        "replaces params data.experiments",
    )
    parser.add_argument("--force", action="store_true", help=outpaths.FORCE_HELP)


#: The experiment roles the later stages read (keys of params `data.experiments`).
ROLES = ("training", "reactive", "preemptive")


def _role_folder(text: str) -> tuple[str, str]:
    """`ROLE=FOLDER` with a known role and a relative folder name, else an argparse error."""
    role, sep, folder = text.partition("=")
    if not sep or role not in ROLES or not folder or Path(folder).is_absolute():
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected ROLE=FOLDER, ROLE one of {', '.join(ROLES)} and FOLDER a "
            "folder under --raw (relative)"
        )
    return role, folder


def experiments(given: list[tuple[str, str]] | None, params: dict[str, str]) -> dict[str, str]:
    """The experiments to read: `--experiment` pairs (each role once), else the params'."""
    if not given:
        return dict(params)
    roles = [role for role, _ in given]
    twice = sorted({r for r in roles if roles.count(r) > 1})
    if twice:
        raise UserError(f"--experiment: role {twice[0]} given more than once")
    return dict(sorted(given, key=lambda pair: ROLES.index(pair[0])))


def experiment_folders(roots: list[Path], experiments: dict[str, str]) -> list[Path]:
    """Each experiment's folder under every root that holds it: what the command reads.

    Refused: a folder outside its root (through `..` or a symlink; the help says "under
    --raw"), and one folder for two roles (the same attempts would be in both).
    """
    found: dict[Path, str] = {}
    for role, folder in experiments.items():
        for root in dict.fromkeys(roots):
            path = root / folder
            if not path.is_dir():
                continue
            where = path.resolve()
            if not where.is_relative_to(root.resolve()):
                raise UserError(
                    f"experiment {role}={folder}: {path} leads outside --raw {root} (to "
                    f"{where}): name a folder under --raw"
                )
            if where in found:
                raise UserError(
                    f"experiment {role}={folder}: the folder of {found[where]} too; each "
                    "role reads its own attempts: name another folder"
                )
            found[where] = f"{role}={folder}"
    return list(found)


def _log_counts(store: Store, out: Path, seconds: float) -> None:
    """Attempts and successes per experiment, then the totals."""
    counts = store.attempts.groupby("experiment", sort=False)["success"].agg(["size", "sum"])
    for key, row in counts.iterrows():
        log.info("%s: %d attempts, %d successes", key, row["size"], row["sum"])
    log.info(
        "wrote %s: %d attempts, %d samples in %.1f s",
        out,
        store.n_attempts,
        store.ft.shape[0],
        seconds,
    )


def run(args: argparse.Namespace) -> int:
    settings = Settings.from_params(params_or_defaults(args.params)["data"])
    settings = replace(settings, experiments=experiments(args.experiment, settings.experiments))
    outpaths.check(
        dirs={"--out": args.out},
        inputs=[args.params, *experiment_folders(args.raw, settings.experiments)],
        force=args.force,
        writes=(ATTEMPTS_FILE, SAMPLES_FILE, META_FILE),
    )
    t0 = time.perf_counter()
    with io.output_dirs(args.out, force=args.force):
        try:
            store = build_store(args.raw, settings)
        except ValidationError as err:
            for problem in summarized(err.problems):
                sys.stdout.write(problem_line(problem) + "\n")
            if any("experiment folder missing" in p.message for p in err.problems):
                log.error("your own layout? name its folders: --experiment ROLE=FOLDER")
            files = len({p.file for p in err.problems})
            log.error("refusing to build the store: %d file(s) have problems (listed above)", files)
            return 1
        store.save(args.out)
    _log_counts(store, args.out, time.perf_counter() - t0)
    return 0
