"""The typed configs and results of the experiments API (``TypedDict``) against what the native side
returns: the same keys, recursively, so that a field added or renamed on either side fails here."""

from __future__ import annotations

import json
import types
import typing
from pathlib import Path
from typing import Any

import pytest

import cvasoccer.experiments as ex
from cvasoccer.errors import ConfigError


def _typed_dicts(t: Any) -> list[Any]:
    """The TypedDicts a field of type ``t`` holds: itself, a member of a union, a list's items."""
    if typing.is_typeddict(t):
        return [t]
    origin = typing.get_origin(t)
    if origin is typing.Union or origin is types.UnionType:
        return [a for a in typing.get_args(t) if typing.is_typeddict(a)]
    return []


def assert_shape(value: Any, td: Any, where: str) -> None:
    """``value`` has exactly the keys of the TypedDict ``td``, recursively."""
    hints = typing.get_type_hints(td)
    assert isinstance(value, dict), where
    assert set(value) == set(hints), f"{where}: extra {set(value) - set(hints)}, missing {set(hints) - set(value)}"
    for key, t in hints.items():
        inner = value[key]
        if typing.get_origin(t) is list and inner:
            (item,) = typing.get_args(t)
            for sub in _typed_dicts(item):
                for i, v in enumerate(inner):
                    assert_shape(v, sub, f"{where}.{key}[{i}]")
        elif inner is not None:
            for sub in _typed_dicts(t):
                assert_shape(inner, sub, f"{where}.{key}")


def test_typed_configs_have_the_native_defaults_keys() -> None:
    assert_shape(ex.default_run_config(), ex.RunConfig, "run")
    tables: dict[ex.Table, Any] = {
        "table1": ex.Table1Config,
        "table2": ex.Table2Config,
        "table3": ex.Table3Config,
        "fig5": ex.Fig5Config,
        "fig6": ex.Fig6Config,
        "diagnostic": ex.DiagnosticConfig,
    }
    for name, td in tables.items():
        assert_shape(ex.default_table_config(name), td, name)


def test_typed_results_have_the_native_results_keys() -> None:
    tiny: ex.RunConfig = {
        "explore": {"episodes": 15},
        "learn": {
            "episodes": 20,
            "eval_trials": 5,
            "quantizer": {"KMeans": {"k": 8, "max_iter": 10, "leading_dims": None}},
        },
    }
    assert_shape(ex.run("shoot", "cva", seed=1, config=tiny), ex.RunResult, "run")
    t2 = ex.table2({"run": tiny, "seeds": 1, "tasks": ["Shoot"]})
    assert_shape(t2, ex.Table2Result, "table2")
    assert len(t2["cells"]) == 2 and len(t2["runs"]) == 2
    f5 = ex.fig5(seed=1, config={"run": {"explore": {"episodes": 12}, "search": {"max_lag": 3}}, "steps": 30})
    assert_shape(f5, ex.Fig5Result, "fig5")
    d = ex.diagnostic({"trials": 4, "speeds": [0.675], "gaps": [[[0, 0], [0, 0]]]})
    assert_shape(d, ex.DiagnosticResult, "diagnostic")
    grid: ex.DiagnosticConfig = {"speeds": [0.5, 1.0], "gaps": [[[0, 0], [0, 0]]], "trials": 4}
    s = ex.speed_curves({"run": tiny, "states": ["current", "cva"], "trials": 6}, grid)
    assert_shape(s, ex.SpeedCurvesResult, "speed_curves")
    assert [c["state"] for c in s["curves"]] == ["current", "cva"]
    assert [p[1] for p in s["points"]] == [0.5, 1.0]
    assert all(len(c["success"]) == 2 and all(0 <= v <= 100 for v in c["success"]) for c in s["curves"])
    with pytest.raises(ConfigError, match="speed_curves.trials"):
        ex.speed_curves({"run": tiny, "trials": 0}, grid)


def test_a_reproduction_config_read_from_a_file_has_the_typed_keys(tmp_path: Path) -> None:
    path = tmp_path / "part.json"
    path.write_text(json.dumps({"table2": {"seeds": 3}}))
    assert_shape(ex.read_config(path), ex.ReproduceConfig, "reproduce")
