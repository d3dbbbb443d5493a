"""Shapes and parameter counts of every model, and the FCN's stream form equals its windows."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from preempt import config
from preempt.models import count_parameters
from preempt.models.fcn import DilatedFCN
from preempt.training.fit import build_model


def keras_fcn_count(window: int, f: tuple[int, int], k: tuple[int, int], d: tuple[int, int]) -> int:
    """The paper network's parameters, counted the way Keras does (valid convs, pool 4)."""
    conv_len = window - (k[0] - 1) * d[0] - (k[1] - 1) * d[1]
    pooled = conv_len // 4  # MaxPool1D(4): stride 4, floor
    return (6 * f[0] * k[0] + f[0]) + (f[0] * f[1] * k[1] + f[1]) + (pooled * f[1] * 50 + 50) + 102


def test_paper_fcn_has_the_papers_63992_parameters() -> None:
    model = build_model(config.compose(["model=paper_fcn"]))
    assert keras_fcn_count(350, (16, 16), (4, 4), (4, 8)) == 63992
    assert count_parameters(model) == 63992
    assert model.pooled_len == 78


def test_khanna_fcn_parameter_count() -> None:
    model = build_model(config.compose(["model=khanna_fcn"]))
    assert count_parameters(model) == keras_fcn_count(350, (8, 8), (2, 2), (2, 4)) == 34792


@pytest.mark.parametrize("name", ["paper_fcn", "khanna_fcn", "gru", "transformer"])
def test_torch_models_map_windows_to_two_logits(name: str) -> None:
    torch.manual_seed(0)
    model = build_model(config.compose([f"model={name}"])).eval()
    assert count_parameters(model) > 0
    x = torch.randn(3, 6, 350)
    assert model(x).shape == (3, 2)
    stream = model.forward_stream(torch.randn(2, 6, 360))
    assert stream.shape == (2, 2, 11)
    with pytest.raises(ValueError, match=r"\(N, 6, 350\)"):
        model(torch.randn(3, 6, 349))


def test_minirocket_fits_and_predicts_two_probabilities() -> None:
    params = config.compose(["model=minirocket", "model.net.n_kernels=84"])
    model = build_model(params)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(20, 6, 350)).astype(np.float32)
    y = np.arange(20) % 2
    x[y == 1, 5] += np.sin(np.arange(350) * 0.25)
    proba = model.fit(x, y).predict_proba(x)
    assert proba.shape == (20, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-9)
    assert ((proba[:, 1] > 0.5) == y).mean() >= 0.9
    with pytest.raises(ValueError, match="expected"):
        model.predict_proba(x[:, :, :100])


@pytest.mark.parametrize("name", ["paper_fcn", "khanna_fcn"])
def test_stream_pass_equals_every_window(name: str) -> None:
    """One pass over a whole attempt gives the per-window network's logits, every window."""
    torch.manual_seed(1)
    model = build_model(config.compose([f"model={name}"])).eval()
    x = torch.randn(2, 6, 700) * 5.0
    with torch.no_grad():
        stream = model.forward_stream(x)  # (2, 2, 351)
        windows = x.unfold(2, 350, 1)  # (2, 6, 351, 350)
        per_window = torch.stack([model(w.permute(1, 0, 2)) for w in windows]).transpose(1, 2)
        assert stream.shape == per_window.shape == (2, 2, 351)
        assert (stream - per_window).abs().max().item() <= 1e-5
        # the sparse path (gather pooled columns) agrees too
        starts = torch.tensor([0, 17, 350])
        sparse = model.window_logits(x[:1], starts)
        assert (sparse - per_window[0][:, starts].T).abs().max().item() <= 1e-5


def test_stream_dropout_draws_one_mask_per_window() -> None:
    """In training mode the stream's dropout masks differ between window positions."""
    torch.manual_seed(2)
    model = DilatedFCN(dropout=0.5).train()
    x = torch.randn(1, 6, 400).expand(1, 6, 400)
    logits = model.forward_stream(x.repeat(1, 1, 1))
    with torch.no_grad():
        eval_logits = model.eval().forward_stream(x)
    assert logits.shape == eval_logits.shape
    assert not torch.allclose(logits, eval_logits)


def test_keras_flatten_order_is_time_major() -> None:
    """Dense weight column j * 16 + c reads pooled time step j of channel c (Keras order)."""
    torch.manual_seed(3)
    model = DilatedFCN(dropout=0.0).eval()
    x = torch.randn(1, 6, 350)
    with torch.no_grad():
        pooled = torch.nn.functional.max_pool1d(model._convs(x), 4)[0]  # (16, 78)
        j, c = 5, 3
        model.dense.weight.zero_()
        model.dense.bias.zero_()
        model.dense.weight[0, j * 16 + c] = 1.0
        model.out.weight.zero_()
        model.out.bias.zero_()
        model.out.weight[1, 0] = 1.0
        assert model(x)[0, 1].item() == pytest.approx(pooled[c, j].item(), abs=1e-6)
