"""`preempt.yamlio`: YAML read by the 1.2 core schema, JSON read as JSON, one-line errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from preempt.yamlio import DocumentError, load_file, load_text


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1e308", 1e308), ("1e-15", 1e-15), ("5e-1", 0.5), ("1E3", 1000.0), ("-2.5e+2", -250.0),
        ("1.", 1.0), (".5", 0.5), ("17", 17), ("017", 17), ("-0", 0), ("+5", 5), ("0o17", 15),
        ("0x1F", 31), (".inf", math.inf), ("-.Inf", -math.inf), ("true", True), ("False", False),
        ("~", None), ("null", None),
        # YAML 1.1 read these as booleans, sexagesimal or underscored numbers, or dates:
        ("yes", "yes"), ("off", "off"), ("1:30", "1:30"), ("1_000", "1_000"),
        ("2001-12-14", "2001-12-14"), ('"false"', "false"), ("'1e3'", "1e3"),
    ],
)  # fmt: skip
def test_plain_scalars_as_meant(text: str, value: object) -> None:
    got = load_text(f"x: {text}")["x"]
    assert got == value and type(got) is type(value)


def test_pyyaml_alone_reads_numbers_as_strings() -> None:
    """The reason for the module: the same text through yaml.safe_load."""
    assert yaml.safe_load("x: 1e-15")["x"] == "1e-15"
    assert yaml.safe_load("x: yes")["x"] is True
    assert load_text("x: 1e-15")["x"] == 1e-15


def test_nan_is_a_float_in_yaml_and_refused_in_json() -> None:
    assert math.isnan(load_text("x: .nan")["x"])
    for constant in ("NaN", "Infinity", "-Infinity"):
        with pytest.raises(DocumentError, match="strict JSON has no NaN"):
            load_text(f'{{"x": {constant}}}', "doc.json")


def test_json_with_tabs_is_read_as_json() -> None:
    assert load_text('{\n\t"a": [1, 5e-1, 1E3],\n\t"b": "\\/"\n}', "d.json") == {
        "a": [1, 0.5, 1000.0],
        "b": "/",
    }
    assert load_text("{a: 5e-1}", "flow.yaml") == {"a": 0.5}  # YAML flow style, not JSON


@pytest.mark.parametrize(
    ("text", "source", "where"),
    [
        ('{"a": 1,}', "bad.json", "bad.json: line 1: not valid JSON"),
        ("a: [1, 2\n", "bad.yaml", "bad.yaml: line 2, column 1: not valid YAML/JSON"),
        ("a: b: c\n", "bad.yaml", "bad.yaml: line 1, column 5: not valid YAML/JSON"),
        ("a: " + "1" * 5000, "big.yaml", "big.yaml: not readable"),
    ],
)
def test_errors_are_one_line_with_the_place(text: str, source: str, where: str) -> None:
    with pytest.raises(DocumentError) as err:
        load_text(text, source)
    assert str(err.value).startswith(where) and "\n" not in str(err.value)


def test_load_file_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(DocumentError, match=r"missing\.yaml: no such file"):
        load_file(tmp_path / "missing.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(DocumentError, match=r"bin\.yaml: line 1: not UTF-8 text"):
        load_file(tmp_path / "bin.yaml")
    (tmp_path / "ok.yaml").write_text("a: [1e-15]\n")
    assert load_file(tmp_path / "ok.yaml") == {"a": [1e-15]}


def test_safe_loader_constructs_no_python_objects() -> None:
    with pytest.raises(DocumentError):
        load_text("x: !!python/object/apply:os.system ['true']")
