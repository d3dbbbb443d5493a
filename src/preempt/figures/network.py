"""Fig. 4B: the dilated FCN's architecture, drawn from the model object itself.

The layers and their output shapes come from a forward pass of a 1 x 6 x 350 window
through `preempt.models.fcn.DilatedFCN` built from params `model.net` (the configuration
the `train` stage uses): a `TorchFunctionMode` records every convolution, activation,
pooling, flatten, dense and dropout call with its output shape, and each convolution or
dense call is matched to its module by its weight tensor (for kernel, dilation and
parameter count). A change to the network changes the figure; nothing is typed by hand.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from matplotlib.patches import FancyBboxPatch
from torch.overrides import TorchFunctionMode

from preempt import config
from preempt.figures.style import FigureInputError, Style, save_figure
from preempt.models.fcn import DilatedFCN

FCN_TARGET = "preempt.models.fcn.DilatedFCN"


@dataclass(frozen=True)
class Layer:
    """One drawn block: what it is, its settings, its output shape, its parameters."""

    kind: str
    detail: str
    shape: tuple[int, ...]  # without the batch dimension
    params: int


def build_model(model_params: Mapping[str, Any]) -> Any:
    """A `DilatedFCN` from params `model` (refuses other architectures by name)."""
    net = dict(model_params["net"])
    target = net.pop("_target_", None)
    if target != FCN_TARGET:
        raise FigureInputError(
            f"params model.net._target_ is {target!r}: fig4b draws {FCN_TARGET} only "
            "(select model=paper_fcn or khanna_fcn)"
        )
    return DilatedFCN(**net)


def trace_layers(model: Any, window: int | None = None) -> list[Layer]:
    """The layers of one forward pass of a zero window (1, C, window), in call order."""
    modules = {
        id(m.weight): m for m in model.modules() if isinstance(m, torch.nn.Conv1d | torch.nn.Linear)
    }
    calls: list[tuple[str, Any, tuple[int, ...]]] = []

    class Recorder(TorchFunctionMode):
        def __torch_function__(self, func, types, args=(), kwargs=None):  # type: ignore[no-untyped-def]
            out = func(*args, **(kwargs or {}))
            name = getattr(func, "__name__", "")
            if isinstance(out, torch.Tensor) and name in (
                "conv1d",
                "relu",
                "max_pool1d",
                "flatten",
                "linear",
                "dropout",
            ):
                weight = args[1] if len(args) > 1 else None
                calls.append((name, modules.get(id(weight)), tuple(out.shape[1:])))
            return out

    n = window or model.window
    x = torch.zeros(1, model.in_channels, n)
    model.eval()
    with torch.no_grad(), Recorder():
        model(x)
    layers = [Layer("Input", f"{model.in_channels} F/T channels", (model.in_channels, n), 0)]
    for name, module, shape in calls:
        if name == "relu" and layers:  # fold the activation into the layer before it
            prev = layers[-1]
            layers[-1] = Layer(prev.kind, prev.detail + ", ReLU", prev.shape, prev.params)
            continue
        n_params = sum(p.numel() for p in module.parameters()) if module is not None else 0
        if name == "conv1d":
            detail = (
                f"{module.out_channels} filters, kernel {module.kernel_size[0]}, "
                f"dilation {module.dilation[0]}"
            )
            layers.append(Layer("Conv1D", detail, shape, n_params))
        elif name == "max_pool1d":
            layers.append(Layer("MaxPool1D", f"pool {model.pool}", shape, 0))
        elif name == "flatten":
            layers.append(Layer("Flatten", "time-major", shape, 0))
        elif name == "linear":
            layers.append(Layer("Dense", f"{module.out_features} units", shape, n_params))
        elif name == "dropout":
            layers.append(Layer("Dropout", f"p = {model.dropout.p:g}", shape, 0))
    if layers[-1].kind == "Dense":
        last = layers[-1]
        layers[-1] = Layer("Dense", last.detail + ", softmax", last.shape, last.params)
    return layers


def make(model_params: Mapping[str, Any], out_stem: str | Path, style: Style) -> dict[str, Path]:
    """Write the architecture figure of the configured FCN."""
    model = build_model(model_params)
    layers = trace_layers(model)
    total = sum(p.numel() for p in model.parameters())
    n = len(layers)
    fig, ax = style.print_figure("double", 2.1)
    ax.set_xlim(0, n)
    ax.set_ylim(0, 1)
    ax.axis("off")
    fs, small = style.font_size, style.small_font
    colours = {
        "Input": "#FFFFFF",
        "Conv1D": style.palette["preemptive"],
        "MaxPool1D": "#56B4E9",
        "Flatten": "#DDDDDD",
        "Dense": style.palette["ours"],
        "Dropout": "#F0E442",
    }
    for i, layer in enumerate(layers):
        x = i + 0.08
        face = colours.get(layer.kind, "#DDDDDD")
        ax.add_patch(
            FancyBboxPatch(
                (x, 0.22),
                0.84,
                0.56,
                boxstyle="round,pad=0.02",
                fc=face,
                ec="black",
                alpha=0.35 if face != "#FFFFFF" else 1,
            )
        )
        ax.text(x + 0.42, 0.70, layer.kind, ha="center", va="center", fontsize=fs, weight="bold")
        ax.text(
            x + 0.42,
            0.52,
            layer.detail.replace(", ", "\n"),
            ha="center",
            va="center",
            fontsize=small,
            linespacing=1.1,
        )
        shape = " × ".join(str(s) for s in layer.shape)
        ax.text(x + 0.42, 0.30, shape, ha="center", va="center", fontsize=small, family="monospace")
        ax.text(
            x + 0.42,
            0.13,
            f"{layer.params:,} params" if layer.params else "",
            ha="center",
            va="center",
            fontsize=small,
        )
        if i:
            ax.annotate(
                "",
                xy=(x - 0.005, 0.5),
                xytext=(x - 0.155, 0.5),
                arrowprops={"arrowstyle": "->", "lw": 0.9},
            )
    ax.set_title(
        f"Dilated FCN failure predictor ({total:,} parameters): P(success), P(failure) of "
        "one window.\nIn each box: the output shape of one window (channels × samples, or units).",
        loc="left",
        fontsize=fs,
    )
    return save_figure(fig, out_stem, style)


def draw(
    name: str, inputs: Mapping[str, Path], out: Path, style: Style, params: Mapping[str, Any]
) -> dict[str, Path]:
    """`preempt figure fig4b_network` (no inputs: the FCN of params `model`)."""
    del name, inputs
    return make(config.section(dict(params), "model"), out, style)
