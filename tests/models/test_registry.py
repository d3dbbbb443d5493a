"""The model registry builds conf/model's networks exactly as Hydra's `instantiate` did
(the same class, arguments and seeded initial weights), and refuses everything else."""

from __future__ import annotations

import functools
from typing import Any

import pytest
import torch

from preempt import config
from preempt.models import count_parameters
from preempt.models.fcn import DilatedFCN
from preempt.models.recurrent import GRUClassifier
from preempt.models.registry import (
    MAX_PARAMETERS,
    NETS,
    ModelConfigError,
    build_net,
    build_optimizer,
)
from preempt.models.rocket import MiniRocketWindows
from preempt.models.transformer import PatchTransformer
from preempt.training.fit import build_model

#: conf/model's torch networks and the class each `_target_` names (what Hydra imported)
TORCH_MODELS = {
    "paper_fcn": DilatedFCN,
    "khanna_fcn": DilatedFCN,
    "gru": GRUClassifier,
    "transformer": PatchTransformer,
}


def conf_model(name: str) -> dict[str, Any]:
    return config.compose([f"model={name}"])["model"]


def paper_net() -> dict[str, Any]:
    return dict(conf_model("paper_fcn")["net"])


@pytest.mark.parametrize("name", sorted(TORCH_MODELS))
def test_conf_nets_equal_a_direct_call_of_the_class(name: str) -> None:
    """The old path called the `_target_` class with the other keys after the seed: the
    registry must give the same weights and leave the RNG where that call left it."""
    net = conf_model(name)["net"]
    torch.manual_seed(11)
    built = build_net(net)
    after_registry = torch.random.get_rng_state()
    torch.manual_seed(11)
    direct = TORCH_MODELS[name](**{k: v for k, v in net.items() if k != "_target_"})
    assert type(built) is type(direct)
    assert torch.equal(after_registry, torch.random.get_rng_state())
    ours, theirs = built.state_dict(), direct.state_dict()
    assert ours.keys() == theirs.keys()
    assert all(torch.equal(ours[k], theirs[k]) for k in ours)


def test_paper_fcn_size_and_seed_determinism() -> None:
    params = config.compose(["model=paper_fcn"])
    torch.manual_seed(0)
    a = build_model(params)  # the train stage's path
    torch.manual_seed(0)
    b = build_model(params)
    torch.manual_seed(1)
    c = build_model(params)
    assert count_parameters(a) == 63992
    assert all(torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters(), strict=True))
    assert not torch.equal(a.dense.weight, c.dense.weight)


def test_conf_minirocket_is_the_estimator_of_its_config() -> None:
    net = conf_model("minirocket")["net"]
    model = build_net(net)
    assert isinstance(model, MiniRocketWindows)
    expected = {"n_jobs": 1, **{k: v for k, v in net.items() if k != "_target_"}}
    assert model.config() == expected


@pytest.mark.parametrize("name", sorted(TORCH_MODELS))
def test_conf_optimizers_are_the_partials_hydra_gave(name: str) -> None:
    cfg = conf_model(name)["optimizer"]
    opt = build_optimizer(cfg)
    assert isinstance(opt, functools.partial)
    assert (
        opt.func
        is {"torch.optim.SGD": torch.optim.SGD, "torch.optim.Adam": torch.optim.Adam}[
            cfg["_target_"]
        ]
    )
    assert opt.args == ()
    assert opt.keywords == {k: v for k, v in cfg.items() if not k.startswith("_")}
    model = torch.nn.Linear(2, 1)
    assert isinstance(opt(model.parameters()), opt.func)


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"window": "350"}, "window"),  # a string where a number belongs
        ({"window": True}, "window"),  # a bool is not an int
        ({"window": 350.0}, "window"),  # nor is a float
        ({"window": 10**400}, "window"),  # out of range (and beyond any float)
        ({"window": 0}, "window"),
        ({"dropout": float("nan")}, "dropout"),
        ({"dropout": float("inf")}, "dropout"),
        ({"dropout": 2.0}, "dropout"),
        ({"dropout": None}, "dropout"),
        ({"filters": [16, True]}, "filters"),
        ({"filters": []}, "filters"),
        ({"filters": list(range(1, 40))}, "filters"),
        ({"filters": {"a": 1}}, "filters"),
        ({"hidden": {"_target_": "os.mkdir", "path": "x"}}, "hidden"),
        ({"hidden": [50]}, "hidden"),
        ({"n_classes": 3}, "n_classes"),  # not an argument a config may set
        ({"_args_": [6]}, "_args_"),
        ({"_partial_": True}, "_partial_"),
        ({"_recursive_": False}, "_recursive_"),
        ({"_convert_": "all"}, "_convert_"),
        ({"__class__": "x"}, "__class__"),
        ({3: 4}, "[3]"),
    ],
)
def test_bad_net_arguments_are_refused_by_name(change: dict[Any, Any], key: str) -> None:
    net = {**paper_net(), **change}
    with pytest.raises(ModelConfigError) as err:
        build_net(net, where="conf.net")
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"conf.net{'' if key.startswith('[') else '.'}{key}")


@pytest.mark.parametrize(
    "target",
    [
        "preempt.models.fcn.torch.load",  # an attribute path under the old allowed prefix
        "preempt.models.fcn.DilatedFCN.__init__",
        "preempt.models.DilatedFCN",  # a real re-export, but not an exact name
        "preempt.models.fcn.DilatedFCN ",
        "os.mkdir",
        "",
        None,
        5,
        ["preempt.models.fcn.DilatedFCN"],
    ],
)
def test_only_exact_class_names_are_built(target: Any) -> None:
    with pytest.raises(ModelConfigError, match=r"^model\.net\._target_ = .*: not one of "):
        build_net({**paper_net(), "_target_": target})


def test_refuses_non_mappings_and_oversized_networks() -> None:
    with pytest.raises(ModelConfigError, match="a mapping"):
        build_net([("_target_", "preempt.models.fcn.DilatedFCN")])  # type: ignore[arg-type]
    huge = {**paper_net(), "window": 10_000, "filters": [1024, 1024], "hidden": 4096}
    with pytest.raises(ModelConfigError, match=f"at most {MAX_PARAMETERS:,}"):
        build_net(huge)  # counted on the meta device: nothing is allocated


def test_constructor_refusals_are_config_errors() -> None:
    net = {**conf_model("transformer")["net"], "patch": 3}  # 350 is no multiple of 3
    with pytest.raises(ModelConfigError, match=r"refuses these arguments \(.*multiple of patch"):
        build_net(net)


def test_every_registered_name_is_its_class_path() -> None:
    for name, (cls, _) in NETS.items():
        assert name == f"{cls.__module__}.{cls.__qualname__}"


@pytest.mark.parametrize(
    ("cfg", "match"),
    [
        ({"_target_": "torch.optim.LBFGS", "_partial_": True}, "not one of torch.optim.SGD"),
        ({"_target_": "torch.optim.sgd.SGD", "_partial_": True}, "not one of"),
        ({"_target_": "torch.optim.SGD", "lr": 0.1}, r"_partial_ = None: must be true"),
        ({"_target_": "torch.optim.SGD", "_partial_": "true"}, "must be true"),
        ({"_target_": "torch.optim.SGD", "_partial_": True, "lr": "0.1"}, r"\.lr = '0\.1'"),
        ({"_target_": "torch.optim.SGD", "_partial_": True, "nesterov": 1}, r"\.nesterov = 1"),
        ({"_target_": "torch.optim.Adam", "_partial_": True, "momentum": 0.9}, r"\.momentum: not"),
        ({"_target_": "torch.optim.Adam", "_partial_": True, "_args_": []}, r"\._args_: special"),
        (
            {"_target_": "torch.optim.SGD", "_partial_": True, "lr": {"_target_": "os.mkdir"}},
            r"\.lr = ",
        ),
        (None, "a mapping"),
    ],
)
def test_optimizer_allow_list(cfg: Any, match: str) -> None:
    with pytest.raises(ModelConfigError, match=match):
        build_optimizer(cfg)
