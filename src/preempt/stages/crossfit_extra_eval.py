"""Stage `crossfit_extra_eval NAME`: the cross-fit with extra data against the plain one.

Scores the out-of-fold traces of stage crossfit_extra@NAME's fold models (--models: the
same training attempts as the plain cross-fit's, `preempt.analysis.oof.score`), and
compares the two cross-fits paired with the paper's rule (`preempt.analysis.extra_data`):
on the out-of-fold traces over a bootstrap of the attempts, and with each fold ensemble
on the zoo's verification attempts over its episode bootstrap (`zoo.policies.bootstrap`).
Writes the arm's out-of-fold traces (--traces) and the metrics (--metrics). An
evaluation stage (decision 0040); stage crossfit_pretrain_eval compares its arm the same
way.

Example:
  preempt crossfit_extra_eval khanna_fcn --store data/store --params params.yaml \\
      --base-models models/crossfit/khanna_fcn \\
      --base-traces metrics/crossfit/khanna_fcn_oof.npz \\
      --models models/crossfit_extra/khanna_fcn \\
      --traces metrics/crossfit_extra/khanna_fcn_oof.npz \\
      --metrics metrics/crossfit_extra/khanna_fcn.json
"""

from __future__ import annotations

import argparse
import logging
from typing import Any

import numpy as np

from preempt import config, io, outpaths
from preempt.analysis import extra_data as compare
from preempt.analysis import intervals, oof
from preempt.analysis.zoo import verification_ids
from preempt.data.episodes import group_episodes
from preempt.data.store import Store
from preempt.detect.ensemble import load_ensemble
from preempt.detect.rule import DecisionRule
from preempt.errors import UserError
from preempt.stages import add_paths
from preempt.stages.crossfit_eval import load_plan, oof_metrics, score

log = logging.getLogger(__name__)

OUTPUTS = {
    "--base-models": "stage crossfit@NAME's export folder (its fold ensemble)",
    "--base-traces": "stage crossfit_eval@NAME's out-of-fold traces (.npz)",
    "--models": "the arm's export folder (fold_K/, plan.json)",
    "--traces": "the arm's out-of-fold traces (.npz) to write",
    "--metrics": "metrics JSON to write",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="zoo model (params zoo.models), e.g. khanna_fcn")
    add_paths(parser, OUTPUTS)


def _weights(params: dict[str, Any], store: Store, n_train: int, ver_ids: np.ndarray) -> Any:
    """(training, verification) bootstrap multiplicities, as the zoo draws them."""
    boot = config.section(params, "zoo", "policies", "bootstrap")
    b = int(boot["replicates"])
    time_source = str(config.section(params, "stats", "time_source"))
    dt = float(config.section(params, "data", "sample_period_s"))
    experiment = str(config.section(params, "detect", "experiment"))
    episode = group_episodes(store.select(experiment), time_source, dt).attempt_episode
    sel_seed = int(config.section(params, "zoo", "selection", "seed"))
    return (
        intervals.weights(np.arange(n_train), b, int(params["seed"])),
        intervals.weights(episode.loc[ver_ids].to_numpy(), b, sel_seed),
    )


def _verification(params: dict[str, Any], store: Store, scorers: list[Any]) -> list[Any]:
    """Each scorer's traces of the zoo's verification attempts (`zoo.max_attempts` of the
    reactive ones for CI-sized runs, all of them otherwise), from the rule's start."""
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    ids = verification_ids(store, params)
    time_source = str(params["stats"]["time_source"])
    dt = float(params["data"]["sample_period_s"])
    return [oof.held_out_traces(store, ids, s, rule, time_source, dt) for s in scorers]


def load_base(args: argparse.Namespace) -> oof.OutOfFold:
    """Stage crossfit_eval@NAME's out-of-fold traces (--base-traces)."""
    try:
        return oof.load(args.base_traces)
    except (OSError, ValueError) as err:
        raise UserError(f"{err}; run `dvc repro crossfit_eval@{args.name}`") from err


def paired(args: argparse.Namespace, stage: str, arm: str) -> tuple[dict[str, Any], Any]:
    """(the arm's plan record with `folds`, metrics): the arm's out-of-fold traces go to
    --traces; the metrics are its out-of-fold AUCs and the paired comparison (`arm` −
    base) with the paper's rule, on the out-of-fold traces and with both fold ensembles
    on the verification attempts."""
    outpaths.check(
        {"--traces": args.traces, "--metrics": args.metrics},
        inputs=[args.store, args.params, args.base_models, args.base_traces, args.models],
    )
    params = config.load_params(args.params)
    base = load_base(args)
    plan, fits = load_plan(args.models, stage)
    if not np.array_equal(plan.attempt_ids, base.traces.attempt_ids):
        raise UserError(
            f"--models {args.models}: not cross-fitted on the attempts of --base-traces; "
            f"run `dvc repro {stage}`"
        )
    store = Store.load(args.store)
    mine = score(params, store, args.models, plan, str(fits["model"]))
    oof.save(args.traces, mine)
    ensembles = [load_ensemble(args.base_models, plan.k), load_ensemble(args.models, plan.k)]
    ver = _verification(params, store, ensembles)
    rule = DecisionRule.from_params(params["detect"], window=int(params["data"]["window"]))
    conf = float(config.section(params, "zoo", "policies", "bootstrap", "confidence"))
    w = _weights(params, store, base.traces.n, ver[0].attempt_ids)
    train, verification = (base.traces, mine.traces), (ver[0], ver[1])
    metrics = {
        "oof": {"base": oof_metrics(base.traces), arm: oof_metrics(mine.traces)},
        **compare.compare(train, verification, rule, w, conf, arm=arm),
    }
    return {"folds": plan.k, **fits}, metrics


def run(args: argparse.Namespace) -> int:
    fits, comparison = paired(args, f"crossfit_extra@{args.name}", "extra")
    metrics = {"model": args.name, "folds": fits["folds"], "extra": fits["extra"]}
    io.write_json(args.metrics, io.json_safe({**metrics, **comparison}))
    diff = comparison["verification"]["extra_minus_base"]["eq1"]
    log.info(
        "%s + %d extra attempts: verification Eq. 1 extra - base %s s %s",
        args.name,
        fits["extra"]["attempts"],
        diff["value_s"],
        diff["ci_s"],
    )
    return 0
