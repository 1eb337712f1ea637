"""The spellings declared once in cvasoccer._names are the ones the native side accepts."""

from __future__ import annotations

import re
import typing
from typing import Any

import pytest

import cvasoccer
import cvasoccer.experiments as ex
from cvasoccer import _names


def native_spellings(config: dict[str, Any]) -> set[str]:
    """The snake_case variant names the native parser lists when ``config`` names none."""
    with pytest.raises(cvasoccer.ConfigError, match="unknown variant `zzz`") as e:
        ex.check_config(config)
    # serde lists many variants as "expected one of `a`, `b`, ...", two as "expected `a` or `b`".
    listed = re.findall(r"`([A-Za-z_]+)`", re.split(r"expected (?:one of )?", str(e.value), maxsplit=1)[1])
    return {name for name in listed if name == name.lower()}


@pytest.mark.parametrize(
    ("field", "alias"),
    [
        ("criterion", _names.Criterion),
        ("innovation_criterion", _names.Criterion),
        ("param_count", _names.ParamCount),
        ("lag_rule", _names.LagRule),
        ("method", _names.Method),
        ("order_rule", _names.OrderRule),
        ("estimator", _names.EstimatorKind),
        ("gain", _names.Gain),
        ("centre", _names.Centre),
    ],
)
def test_search_settings_accept_exactly_their_declared_spellings(field: str, alias: Any) -> None:
    assert native_spellings({"search": {field: "zzz"}}) == set(typing.get_args(alias))
    for value in typing.get_args(alias):
        ex.check_config({"search": {field: value}})


def test_past_task_and_state_spellings_match_the_native_ones() -> None:
    # An integer past is the native `fixed` variant.
    assert native_spellings({"search": {"past": "zzz"}}) == {*typing.get_args(_names.Past), "fixed"}
    assert native_spellings({"shoot": {"kind": "zzz"}}) == set(typing.get_args(_names.Task))
    per_state = [{"state": "zzz", "quantizer": {"bins": {"bins_per_dim": 3}}}]
    assert native_spellings({"learn": {"per_state": per_state}}) == set(typing.get_args(_names.State))
    assert native_spellings({"learn": {"truth_view": {"ball": "zzz"}}}) == set(typing.get_args(_names.TruthViewKind))
    assert native_spellings({"learn": {"estimator_frames": "zzz"}}) == set(
        typing.get_args(_names.EstimatorFrames)
    )
