"""The exception classes across the boundary: which class, which message, which attributes."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest

import cvasoccer
import cvasoccer.errors as errors
import cvasoccer.experiments as ex
from cvasoccer import _cvasoccer


def test_native_module_raises_the_classes_of_cvasoccer_errors() -> None:
    # The extension defines no exception class of its own: it raises those declared in Python.
    native = [v for v in vars(_cvasoccer).values() if isinstance(v, type) and issubclass(v, BaseException)]
    assert native == []
    with pytest.raises(errors.InvalidInputError) as bad_kind:
        _cvasoccer.default_task_config("dribble")  # type: ignore[arg-type]
    assert type(bad_kind.value) is errors.InvalidInputError
    assert str(bad_kind.value) == "task must be 'shoot' or 'pass', got \"dribble\""
    with pytest.raises(errors.ShapeError) as shape:
        _cvasoccer.identify_segments(
            [(np.zeros((10, 2)), np.zeros((9, 3)))],
            max_lag=2,
            horizon=None,
            max_order=None,
            criterion="aic",
            param_count="larimore",
            lag_rule="common_sample",
            lag_tolerance=0.1,
            method="future_inputs_removed",
        )
    assert type(shape.value) is errors.ShapeError
    assert "u has 10 rows, y has 9" in str(shape.value)


def test_a_bad_setting_is_a_config_error_naming_its_field() -> None:
    with pytest.raises(errors.ConfigError) as caught:
        _cvasoccer.check_run_config(json.dumps({"learn": {"eval_trials": 0}}))
    e = caught.value
    assert type(e) is errors.ConfigError and isinstance(e, ValueError)
    assert e.field == "learn.eval_trials"
    assert str(e) == "invalid config `learn.eval_trials`: must be > 0"
    # A key that is not a setting: the message and the field name its path.
    with pytest.raises(errors.ConfigError, match="unknown setting `learn.episodez`") as unknown:
        _cvasoccer.check_run_config(json.dumps({"learn": {"episodez": 1}}))
    assert unknown.value.field == "learn.episodez"
    # The field survives a process boundary (a sweep's pool pickles the trial's error).
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is errors.ConfigError
    assert (str(back), back.field) == (str(e), "learn.eval_trials")


def test_a_sweep_keeps_the_field_of_the_config_error_it_reports(tmp_path: Path) -> None:
    with pytest.raises(errors.ConfigError, match="grid point 0") as caught:
        ex.sweep({"learn.eval_trials": [0]}, seeds=[1], out=tmp_path, progress=False)
    assert caught.value.field == "learn.eval_trials"


def test_an_unreadable_file_is_a_file_error_with_its_path(tmp_path: Path) -> None:
    missing = tmp_path / "missing.json"
    with pytest.raises(errors.FileError) as caught:
        ex.read_config(missing)
    e = caught.value
    assert isinstance(e, OSError) and isinstance(e, cvasoccer.CvaSoccerError)
    assert not isinstance(e, ValueError)
    assert e.path == str(missing)
    assert str(e).startswith(f"i/o error on {missing}: ")
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is errors.FileError and back.path == e.path and str(back) == str(e)
    # A file that is not JSON settings names the file too.
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(errors.FileError, match="not a valid configuration") as parsed:
        ex.read_config(broken)
    assert parsed.value.path == str(broken)
    # A key that is not a setting is a bad setting, not a bad file.
    typo = tmp_path / "typo.json"
    typo.write_text(json.dumps({"table2": {"seedz": 3}}))
    with pytest.raises(errors.ConfigError, match="table2.seedz is not a setting"):
        ex.read_config(typo)


def test_read_config_merges_a_partial_file_into_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "part.json"
    path.write_text(json.dumps({"table2": {"seeds": 3, "run": {"learn": {"q": {"lambda": 0.5}}}}}))
    cfg = ex.read_config(path)
    assert cfg["table2"]["seeds"] == 3
    assert cfg["table2"]["run"]["learn"]["q"]["lambda"] == 0.5
    # What the file leaves out keeps the default of its place.
    default = ex.default_table_config("table2")
    assert cfg["table2"]["first_seed"] == default["first_seed"]
    assert cfg["table2"]["run"]["learn"]["episodes"] == default["run"]["learn"]["episodes"]
    assert cfg["table1"] == ex.default_table_config("table1")


def test_the_native_module_raises_exactly_the_classes_declared_here() -> None:
    # The Rust side declares the classes it raises once (crates/py/src/errors.rs); each is one
    # of cvasoccer.errors, and every class here but the Python-only WorkerError is raised there.
    native = set(_cvasoccer.constants()["error_classes"])
    assert native == set(errors.__all__) - {"WorkerError"}
