"""Malicious model files: nothing in them runs, and each is one clear error.

Every `model.pt` here is a real `torch.save` file whose model config would run code
under Hydra's `instantiate` (nested `_target_`s, attribute paths under
`preempt.models.`, `_args_`, `_partial_`, `_recursive_`, `torch.load` of an embedded
pickle) or that holds a pickle payload itself; each payload would create the directory
`sentinel` in tmp_path. Every `model.npz` is a real `.npz` with a broken header or
arrays. The loaders must refuse each with a one-line `ModelFileError` (`RocketFileError`)
naming the file and the key, the sentinel must stay absent, and the commands that load
models must exit 2 with that line (a `UserError`), not a traceback.
"""

from __future__ import annotations

import io
import json
import logging
import os
import pickle
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
import torch

from preempt.cli import main
from preempt.detect.scorer import ModelFileError, TorchScorer, build_net, load_scorer
from preempt.models.rocket import MiniRocketWindows, RocketFileError
from preempt.paths import PROJECT_ROOT
from preempt.training.module import Detector

PARAMS = PROJECT_ROOT / "params.yaml"
FCN = "preempt.models.fcn.DilatedFCN"
TINY = {
    "_target_": FCN,
    "in_channels": 6,
    "window": 40,
    "filters": [2, 2],
    "kernels": [2, 2],
    "dilations": [1, 2],
    "pool": 2,
    "hidden": 4,
}


class MkdirOnLoad:
    """Unpickling this calls os.mkdir(path): the sentinel of code run from a file."""

    def __init__(self, path: Path) -> None:
        self.path = str(path)

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (os.mkdir, (self.path,))


def one_line(message: object, *parts: str) -> str:
    """`message` as text, checked to be one line without a traceback, holding `parts`."""
    text = str(message)
    assert "\n" not in text and "Traceback" not in text, text
    for part in parts:
        assert part in text, (part, text)
    return text


def refused(path: Path, *parts: str) -> str:
    """The one-line `ModelFileError` that `load_scorer(path)` raises, holding the path and
    `parts`."""
    with pytest.raises(ModelFileError) as err:
        load_scorer(path)
    return one_line(err.value, str(path), *parts)


@pytest.fixture
def sentinel(tmp_path: Path) -> Path:
    return tmp_path / "sentinel"


@pytest.fixture(scope="module")
def good_state() -> dict[str, torch.Tensor]:
    """The weights `preempt train` would export for TINY (Detector: model.*, mean, std)."""
    model = build_net(TINY, seed=0)
    return Detector(model, torch.zeros(6), torch.ones(6)).state_dict()


def save_pt(path: Path, state: dict[str, Any], model: Any) -> Path:
    torch.save({"state_dict": state, "model": model}, path)
    return path


def pickle_bytes(sentinel: Path) -> bytes:
    buffer = io.BytesIO()
    torch.save(MkdirOnLoad(sentinel), buffer)
    return buffer.getvalue()


def test_the_untampered_file_loads(tmp_path: Path, good_state: dict[str, torch.Tensor]) -> None:
    """The control: the attacks below differ from a working export only in their payload."""
    path = save_pt(tmp_path / "model.pt", good_state, {"net": TINY})
    scorer = load_scorer(path)
    assert isinstance(scorer, TorchScorer)
    assert scorer.stream_probs(np.zeros((45, 6))).shape == (6, 2)


def net_payloads(sentinel: Path, pickle_file: Path) -> dict[str, tuple[dict[str, Any], str]]:
    """name -> (model.net config, the key the error must name)."""
    mkdir = {"_target_": "os.mkdir", "path": str(sentinel)}
    load = {
        "_target_": "preempt.models.fcn.torch.load",
        "f": str(pickle_file),
        "weights_only": False,
    }
    embedded = {
        "_target_": "preempt.models.fcn.torch.load",
        "f": {"_target_": "io.BytesIO", "initial_bytes": pickle_bytes(sentinel)},
        "weights_only": False,
    }
    return {
        "os.system": ({"_target_": "os.system", "_args_": [f"mkdir {sentinel}"]}, "_target_"),
        "builtins.exec": (
            {"_target_": "builtins.exec", "_args_": [f"import os; os.mkdir({str(sentinel)!r})"]},
            "_target_",
        ),
        "os.mkdir": (mkdir, "_target_"),
        "attribute path under preempt.models.": (load, "_target_"),
        "method of a registered class": ({**TINY, "_target_": f"{FCN}.__init__"}, "_target_"),
        "nested _target_ in an argument": ({**TINY, "hidden": mkdir}, "model.net.hidden"),
        "nested _target_ in a list": ({**TINY, "filters": [mkdir, 2]}, "model.net.filters"),
        "nested torch.load of a pickle file": ({**TINY, "dropout": load}, "model.net.dropout"),
        "nested torch.load of an embedded pickle": (
            {**TINY, "dropout": embedded},
            "model.net.dropout",
        ),
        "_args_": ({**TINY, "_args_": [mkdir]}, "model.net._args_"),
        "_partial_": ({**TINY, "_partial_": True}, "model.net._partial_"),
        "_recursive_": ({**TINY, "_recursive_": False}, "model.net._recursive_"),
        "_convert_": ({**TINY, "_convert_": "all"}, "model.net._convert_"),
        "a string for a number": ({**TINY, "hidden": "4"}, "model.net.hidden"),
        "a bool for an int": ({**TINY, "pool": True}, "model.net.pool"),
        "an unknown argument": ({**TINY, "n_classes": 3}, "model.net.n_classes"),
        "a non-torch model": (
            {"_target_": "preempt.models.rocket.MiniRocketWindows", "window": 40},
            "not a torch model",
        ),
    }


ATTACKS = sorted(net_payloads(Path("s"), Path("p")))


@pytest.mark.parametrize("name", ATTACKS)
def test_malicious_net_configs_run_nothing(
    name: str, tmp_path: Path, sentinel: Path, good_state: dict[str, torch.Tensor]
) -> None:
    pickle_file = tmp_path / "payload.pt"
    torch.save(MkdirOnLoad(sentinel), pickle_file)
    net, key = net_payloads(sentinel, pickle_file)[name]
    path = save_pt(tmp_path / "model.pt", good_state, {"net": net})
    refused(path, key)
    assert not sentinel.exists()


@pytest.mark.parametrize(
    ("checkpoint", "key"),
    [
        (lambda s, m: {"state_dict": s, "model": {"net": TINY, "decision_period": m}}, "period"),
        (lambda s, m: {"state_dict": s, "model": {"net": TINY, "decision_period": "5"}}, "period"),
        (lambda s, m: {"state_dict": {**s, "mean": m}, "model": {"net": TINY}}, "state_dict"),
        (lambda s, m: {"state_dict": [m], "model": {"net": TINY}}, "state_dict"),
        (lambda s, m: {"state_dict": s, "model": {"net": m}}, "_target_"),
        (lambda s, m: {"state_dict": s, "model": m}, "'net'"),
        (lambda s, m: {"state_dict": s, "model": {"net": [TINY]}}, "'net'"),
        (lambda s, m: {"state_dict": {}, "model": {"net": TINY}}, "weights do not fit"),
        (lambda s, m: m, "state_dict"),
    ],
)
def test_malicious_checkpoint_structure_runs_nothing(
    checkpoint: Callable[[dict[str, Any], dict[str, Any]], Any],
    key: str,
    tmp_path: Path,
    sentinel: Path,
    good_state: dict[str, torch.Tensor],
) -> None:
    mkdir = {"_target_": "os.mkdir", "path": str(sentinel)}
    path = tmp_path / "model.pt"
    torch.save(checkpoint(good_state, mkdir), path)
    refused(path, key)
    assert not sentinel.exists()


def test_a_pickle_payload_is_refused_by_weights_only(
    tmp_path: Path, sentinel: Path, good_state: dict[str, torch.Tensor]
) -> None:
    path = tmp_path / "model.pt"
    torch.save({"state_dict": good_state, "model": {"net": TINY}, "x": MkdirOnLoad(sentinel)}, path)
    message = refused(path, "mkdir")
    assert "weights_only=False" not in message  # torch's advice to load it unsafely is dropped
    assert not sentinel.exists()
    # the payload is live: an unsafe load of the same file runs it
    torch.load(path, weights_only=False)
    assert sentinel.is_dir()


# --- model.npz -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def rocket_arrays(tmp_path_factory: pytest.TempPathFactory) -> dict[str, np.ndarray]:
    """The arrays of a real (tiny) MiniRocket export, header included."""
    rng = np.random.default_rng(0)
    x = rng.normal(size=(16, 6, 40)).cumsum(-1)
    y = np.arange(16) % 2
    model = MiniRocketWindows(in_channels=6, window=40, n_kernels=84, seed=1).fit(x, y)
    path = model.save(tmp_path_factory.mktemp("rocket") / "model.npz", extra={"model": {}})
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def header_of(arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    return json.loads(str(arrays["header"]))


def with_header(arrays: dict[str, np.ndarray], change: Callable[[dict[str, Any]], Any]) -> dict:
    """`arrays` with the header `change(header)` (a str is the header's text as it is)."""
    changed = change(header_of(arrays))
    return {
        **arrays,
        "header": np.asarray(changed if isinstance(changed, str) else json.dumps(changed)),
    }


def estimator(**change: Any) -> Callable[[dict[str, Any]], dict[str, Any]]:
    return lambda h: {**h, "estimator": {**h["estimator"], **change}}


def seed_text(text: str) -> Callable[[dict[str, Any]], str]:
    """The header's JSON with the seed's value written as `text` (what json.dumps cannot)."""
    return lambda h: json.dumps(h).replace('"seed": 1', f'"seed": {text}')


def drop(*keys: str) -> Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]]:
    return lambda a: {k: v for k, v in a.items() if k not in keys}


def array(key: str, value: Callable[[np.ndarray], np.ndarray]) -> Callable[[dict], dict]:
    return lambda a: {**a, key: value(a[key])}


NPZ_ATTACKS: dict[str, tuple[Callable[[dict[str, np.ndarray]], dict[str, Any]], str]] = {
    "bad JSON": (lambda a: with_header(a, lambda h: '{"format": '), "header is not valid JSON"),
    "header not an object": (lambda a: with_header(a, lambda h: [h]), "must be a JSON object"),
    "header a number array": (lambda a: {**a, "header": np.asarray(5)}, "one JSON string"),
    "NaN in the header": (
        lambda a: with_header(a, seed_text("NaN")),
        "NaN",
    ),
    "other format": (lambda a: with_header(a, lambda h: {**h, "format": "v0"}), "header.format"),
    "header lacks extra": (
        lambda a: with_header(a, lambda h: {k: v for k, v in h.items() if k != "extra"}),
        "header lacks ['extra']",
    ),
    "unknown header key": (
        lambda a: with_header(a, lambda h: {**h, "_target_": "x"}),
        "header holds unexpected ['_target_']",
    ),
    "extra not an object": (lambda a: with_header(a, lambda h: {**h, "extra": []}), "extra"),
    "aeon not a string": (lambda a: with_header(a, lambda h: {**h, "aeon": 1}), "header.aeon"),
    "estimator lacks window": (
        lambda a: with_header(
            a,
            lambda h: {
                **h,
                "estimator": {k: v for k, v in h["estimator"].items() if k != "window"},
            },
        ),
        "header.estimator: lacks window",
    ),
    "estimator not an object": (
        lambda a: with_header(a, lambda h: {**h, "estimator": [1]}),
        "header.estimator",
    ),
    "window a string": (lambda a: with_header(a, estimator(window="40")), "estimator.window"),
    "in_channels a bool": (
        lambda a: with_header(a, estimator(in_channels=True)),
        "estimator.in_channels",
    ),
    "huge n_kernels": (lambda a: with_header(a, estimator(n_kernels=10**12)), "n_kernels"),
    "huge window": (lambda a: with_header(a, estimator(window=10**9)), "estimator.window"),
    "an int of 5000 digits": (
        lambda a: with_header(a, seed_text("9" * 5000)),
        "header is not valid JSON",
    ),
    "estimator _target_": (
        lambda a: with_header(a, estimator(_target_="os.mkdir")),
        "estimator._target_",
    ),
    "window that the dilations do not fit": (
        lambda a: with_header(a, estimator(window=8)),  # a 9-tap kernel spans 8 d + 1
        "array dilations",
    ),
    "channel_indices float64": (
        array("channel_indices", lambda v: v.astype(np.float64)),
        "array channel_indices must hold 1-D int32",
    ),
    "biases float64": (array("biases", lambda v: v.astype(np.float64)), "array biases"),
    "coef 2-D": (array("coef", lambda v: v[None]), "array coef"),
    "coef too short": (array("coef", lambda v: v[1:]), "array coef"),
    "coef NaN": (array("coef", lambda v: np.full_like(v, np.nan)), "array coef"),
    "scale zero": (array("scale", np.zeros_like), "array scale"),
    "channel index out of bounds": (
        array("channel_indices", lambda v: np.full_like(v, 6)),
        "array channel_indices",
    ),
    "too many channels per combination": (
        array("n_channels_per_combination", lambda v: v * 0 + 7),
        "array n_channels_per_combination",
    ),
    "dilation beyond the window": (
        array("dilations", lambda v: v * 100),
        "array dilations",
    ),
    "features per dilation negative": (
        array("n_features_per_dilation", lambda v: -v),
        "array n_features_per_dilation",
    ),
    "intercept empty": (array("intercept", lambda v: v[:0]), "array intercept"),
    "coef missing": (drop("coef"), "archive lacks ['coef']"),
    "header missing": (drop("header"), "lacks the header"),
    "an unexpected array": (
        lambda a: {**a, "evil": np.zeros(1)},
        "archive holds unexpected ['evil']",
    ),
    "object array header": (
        lambda a: {**a, "header": np.array([{"a": 1}], dtype=object)},
        "array 'header' unreadable",
    ),
    "object array coef": (
        array("coef", lambda v: np.array([{"a": 1}], dtype=object)),
        "array 'coef' unreadable",
    ),
}


@pytest.mark.parametrize("name", sorted(NPZ_ATTACKS))
def test_malicious_npz_files_are_refused_by_key(
    name: str, tmp_path: Path, rocket_arrays: dict[str, np.ndarray]
) -> None:
    mutate, key = NPZ_ATTACKS[name]
    path = tmp_path / "model.npz"
    np.savez(path, **mutate(rocket_arrays))
    with pytest.raises(RocketFileError) as err:
        MiniRocketWindows.load(path)
    one_line(err.value, str(path), key)
    refused(path, key)


def test_the_untampered_npz_loads(tmp_path: Path, rocket_arrays: dict[str, np.ndarray]) -> None:
    path = tmp_path / "model.npz"
    np.savez(path, **rocket_arrays)
    model, header = MiniRocketWindows.load(path)
    assert header["estimator"]["window"] == 40
    assert model.predict_proba(np.zeros((2, 6, 40))).shape == (2, 2)


def test_npz_that_is_no_export_runs_nothing(tmp_path: Path, sentinel: Path) -> None:
    files = {
        "pickle.npz": (pickle.dumps(MkdirOnLoad(sentinel)), "not a MiniRocket .npz"),
        "torch.npz": (pickle_bytes(sentinel), "lacks the header"),  # a zip of a pickle
        "junk.npz": (b"\x00" * 64, "not a MiniRocket .npz"),
    }
    for name, (content, reason) in files.items():
        path = tmp_path / name
        path.write_bytes(content)
        refused(path, reason)
    assert not sentinel.exists()


def test_npz_object_array_payload_runs_nothing(
    tmp_path: Path, sentinel: Path, rocket_arrays: dict[str, np.ndarray]
) -> None:
    path = tmp_path / "model.npz"
    np.savez(path, **{**rocket_arrays, "coef": np.array([MkdirOnLoad(sentinel)], dtype=object)})
    refused(path, "array 'coef' unreadable")
    assert not sentinel.exists()


def test_npz_decision_period_is_checked(
    tmp_path: Path, rocket_arrays: dict[str, np.ndarray]
) -> None:
    path = tmp_path / "model.npz"
    bad = with_header(rocket_arrays, lambda h: {**h, "extra": {"model": {"decision_period": "5"}}})
    np.savez(path, **bad)
    refused(path, "header.extra.model.decision_period")


# --- the commands that load models ---------------------------------------------------


@pytest.fixture
def evil_pt(tmp_path: Path, sentinel: Path, good_state: dict[str, torch.Tensor]) -> Path:
    mkdir = {"_target_": "os.mkdir", "path": str(sentinel)}
    return save_pt(tmp_path / "evil.pt", good_state, {"net": {**TINY, "hidden": mkdir}})


def run_cli(argv: list[str], caplog: pytest.LogCaptureFixture) -> tuple[int, str]:
    """(exit status, the one error line) of `preempt ARGV` run in this process."""
    caplog.clear()
    with caplog.at_level(logging.ERROR, logger="preempt"):
        rc = main(argv)
    errors = [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR]
    assert len(errors) == 1, errors
    return rc, errors[0]


def test_detect_exits_with_one_line(
    evil_pt: Path,
    store_dir: Path,
    tmp_path: Path,
    sentinel: Path,
    caplog: pytest.LogCaptureFixture,
) -> None:
    out = tmp_path / "detect.json"
    argv = ["detect", "--store", str(store_dir), "--model", str(evil_pt), "--params", str(PARAMS)]
    argv += ["--out", str(out), "--decisions", str(tmp_path / "decisions.csv")]
    argv += ["--experiment-stats", str(tmp_path / "none.json")]
    argv += ["--headline", str(tmp_path / "headline.json")]
    rc, message = run_cli(argv, caplog)
    assert rc == 2
    one_line(message, str(evil_pt), "model.net.hidden")
    assert not out.exists() and not sentinel.exists()


def test_zoo_exits_with_one_line(
    evil_pt: Path,
    store_dir: Path,
    tmp_path: Path,
    sentinel: Path,
    caplog: pytest.LogCaptureFixture,
) -> None:
    zoo_dir = tmp_path / "zoo"
    (zoo_dir / "gru").mkdir(parents=True)
    evil_pt.rename(zoo_dir / "gru" / "model.pt")
    argv = ["zoo", "--models", "gru", "--zoo-dir", str(zoo_dir), "--store", str(store_dir)]
    argv += ["--params", str(PARAMS), "--out", str(tmp_path / "zoo.json")]
    argv += ["--table", str(tmp_path / "zoo.csv"), "--no-progress"]
    argv += ["--curves", str(tmp_path / "c.json")]
    argv += ["--experiment-stats", str(tmp_path / "none.json")]
    rc, message = run_cli(argv, caplog)
    assert rc == 2
    one_line(message, str(zoo_dir / "gru" / "model.pt"), "model.net.hidden")
    assert not sentinel.exists() and not (tmp_path / "zoo.json").exists()


def test_figure_exits_with_one_line(
    store_dir: Path,
    tmp_path: Path,
    rocket_arrays: dict[str, np.ndarray],
    caplog: pytest.LogCaptureFixture,
) -> None:
    model = tmp_path / "model.npz"
    np.savez(model, **with_header(rocket_arrays, lambda h: "[1, 2]"))
    decisions = tmp_path / "decisions.csv"
    row = {"attempt_id": 0, "success": True, "code": 0, "duration_s": 8.0}
    row |= {"decision_index": -1, "decision_time_s": float("nan")}  # unclassified
    pd.DataFrame([{**row, "source": "ours", "set": "reactive"}]).to_csv(decisions, index=False)
    argv = ["figure", "fig5a_unclassified", "--out", str(tmp_path / "fig"), "--params"]
    argv += [str(PARAMS), "--input", f"store={store_dir}", "--input", f"model={model}"]
    argv += ["--input", f"decisions={decisions}"]
    rc, message = run_cli(argv, caplog)
    assert rc == 2
    one_line(message, str(model), "header must be a JSON object")
    assert not list(tmp_path.glob("fig*"))


def test_collect_preemptive_exits_with_one_line_and_no_traceback(
    evil_pt: Path, tmp_path: Path, sentinel: Path
) -> None:
    """The console script itself: exit status 2, one line on stderr, nothing simulated."""
    out = tmp_path / "sim"
    cmd = [sys.executable, "-m", "preempt.cli", "collect", "--policy", "preemptive"]
    cmd += ["--model", str(evil_pt), "--out", str(out), "--attempts", "0", "--episodes", "1"]
    cmd += ["--params", str(PARAMS), "--workers", "2", "--no-progress"]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if " ERROR " in line]
    assert len(errors) == 1, result.stderr
    one_line(errors[0], str(evil_pt), "model.net.hidden")
    assert not sentinel.exists()
    assert not out.exists() or not any(out.iterdir())
