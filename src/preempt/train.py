"""Stage `train`: fit the window classifier (default: the paper's dilated FCN) on the
`training` experiment and export the detector.

Writes OUT/model.pt (weights + model config; torch.load(weights_only=True)), OUT/detector.onnx
(raw F/T windows (N, 6, 350) -> [P(success), P(failure)]), the metrics JSON (with the
downstream numbers of `preempt.training.downstream`: the paper's rule and Eq. 1 on the
validation attempts, and on the held-out reactive test set), the results row
`fcn_parameters`, and DVCLive curves. Lightning's checkpoints (best and last) live in
--work-dir; an interrupted run resumes from last.ckpt when rerun.

Grids use the Hydra app of this module:
  python -m preempt.train -m model=paper_fcn,khanna_fcn,gru seed=0,1,2 [+store=data/store]
  python -m preempt.train -m hydra/launcher=joblib_local ...   (local parallel jobs)
and `preempt train-aggregate multirun/<date>/<time>` tabulates a sweep (mean ± SD).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from preempt import io
from preempt.paths import PARAMS_FILE, RESULTS_FRAGMENT_DIR, STORE_DIR

log = logging.getLogger(__name__)

PAPER_FCN_PARAMETERS = 63992


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--store", type=Path, default=STORE_DIR, help="the Store (data/store)")
    parser.add_argument("--out", type=Path, default=Path("models"), help="exported model dir")
    parser.add_argument(
        "--work-dir",
        type=Path,
        default=Path("checkpoints/train"),
        help="Lightning checkpoints (best.ckpt, last.ckpt), kept for resuming",
    )
    parser.add_argument("--metrics", type=Path, default=Path("metrics/train.json"))
    parser.add_argument("--live-dir", type=Path, default=Path("metrics/train_live"))
    parser.add_argument(
        "--results", type=Path, default=RESULTS_FRAGMENT_DIR / "train.json", help="results row"
    )
    parser.add_argument("--params", type=Path, default=PARAMS_FILE, help="params.yaml")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--force", action="store_true", help=io.FORCE_HELP)


def results_fragment(params: dict[str, Any]) -> Any:
    """The results row `fcn_parameters`: the paper FCN's size, counted from the model."""
    from preempt.models import count_parameters
    from preempt.results import Fragment, Row
    from preempt.training.fit import build_model

    paper = {**params, "model": {**params["model"], "net": _paper_net(params)}}
    n = count_parameters(build_model(paper))
    return Fragment(
        rows=[
            Row(
                id="fcn_parameters",
                quantity="trainable parameters of the dilated FCN (350 x 6 window)",
                paper=PAPER_FCN_PARAMETERS,
                reproduced=n,
                unit="count",
                note="counted from preempt.models.fcn.DilatedFCN built from conf/model/paper_fcn",
            )
        ]
    )


def _paper_net(params: dict[str, Any]) -> dict[str, Any]:
    from preempt import config

    paper = config.compose(["model=paper_fcn"])
    net = dict(paper["model"]["net"])
    net["window"] = int(params["data"]["window"])
    return net


def run_one(
    params: dict[str, Any],
    store_dir: Path,
    work_dir: Path,
    out_dir: Path | None,
    metrics_path: Path,
    live_dir: Path | None,
    progress: bool = True,
) -> dict[str, Any]:
    """Load the Store, fit, export (torch models) and write the metrics JSON."""
    import torch

    from preempt.data.store import Store
    from preempt.training.fit import export, fit

    store = Store.load(store_dir)
    metrics, trained = fit(params, store, work_dir, live_dir=live_dir, progress=progress)
    is_torch = isinstance(getattr(trained, "model", None), torch.nn.Module)
    if is_torch:  # the paper's rule and Eq. 1 on the validation (and test) attempts
        from preempt.training import downstream

        metrics.update(downstream.evaluate(params, store, trained, trained.val_attempt_ids))
    if out_dir is not None and is_torch:
        with io.atomic_dir(out_dir) as tmp:
            export(trained, params, tmp)
        metrics["exported"] = [str(out_dir / n) for n in ("model.pt", "detector.onnx")]
    elif out_dir is not None and hasattr(trained, "save"):  # MiniRocket: arrays, no pickle
        from preempt.models.rocket import export_stage_outputs

        paths = export_stage_outputs(trained, params, metrics, out_dir, work_dir, live_dir)
        metrics["exported"] = [str(p) for p in paths]
    io.write_json(metrics_path, metrics)
    log.info(
        "%s seed %s: val window AUC %s, attempt AUC %s, Eq. 1 makespan %s s -> %s",
        metrics["model"],
        metrics["seed"],
        metrics.get("val_window_auc"),
        metrics.get("val_attempt_auc"),
        metrics.get("val_eq1_preemptive_s"),
        metrics_path,
    )
    return metrics


def run(args: argparse.Namespace) -> int:
    from preempt import config

    params = config.load_params(args.params)
    for key in ("model", "train", "data", "seed"):
        config.section(params, key)
    with io.output_dirs(args.out, force=args.force):  # refused before, not after, training
        run_one(
            params,
            args.store,
            args.work_dir,
            args.out,
            args.metrics,
            args.live_dir,
            progress=not args.no_progress,
        )
    results_fragment(params).write(args.results)
    log.info("wrote %s", args.results)
    return 0


def _hydra_main() -> None:
    import hydra
    from omegaconf import DictConfig, OmegaConf

    @hydra.main(config_path="../../conf", config_name="config", version_base=None)
    def main(cfg: DictConfig) -> float | None:
        from hydra.core.hydra_config import HydraConfig
        from hydra.utils import to_absolute_path

        from preempt import log as plog

        plog.setup()
        params: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True)  # type: ignore[assignment]
        out = Path(HydraConfig.get().runtime.output_dir)
        store = Path(to_absolute_path(str(params.pop("store", STORE_DIR))))
        metrics = run_one(
            params,
            store,
            work_dir=out,
            out_dir=out / "model",
            metrics_path=out / "metrics.json",
            live_dir=out / "dvclive",
            progress=bool(params.pop("progress", False)),
        )
        value = metrics.get("val_loss")
        return float(value) if value is not None else None

    main()


if __name__ == "__main__":
    _hydra_main()
