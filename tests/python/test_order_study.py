"""scripts/order_study.py: the penalty table scores other criteria on the identification's own fits."""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import cvasoccer

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def past_cap(samples: int, m: int, q: int, max_past: int = 20) -> int:
    """The search's cap on the past of one record, as order.rs states it: 10 (p (m + q) + m + 1)
    samples beyond the past."""
    p = max_past
    while p > 1 and samples - p < 10 * (p * (m + q) + m + 1):
        p -= 1
    return p


def load_study() -> ModuleType:
    """The script as a module. It puts scripts/ on sys.path and sets thread-count variables when
    imported: both are restored here, and neither it nor bench_sippy stays in sys.modules."""
    saved_env, saved_path = dict(os.environ), list(sys.path)
    saved_modules = {name: sys.modules.get(name) for name in ("order_study", "bench_sippy")}
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("order_study", SCRIPTS / "order_study.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["order_study"] = module  # dataclasses look their module up by name
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path[:] = saved_path
        os.environ.clear()
        os.environ.update(saved_env)
        for name, old in saved_modules.items():
            if old is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = old


def test_the_recovered_fit_terms_are_the_identifications_own() -> None:
    study = load_study()
    bs = study.bs
    for case in bs.random_cases(4, 5):
        r = study.run_case(case, [1.5], val_samples=3000)
        # N_eff·ln|R̂_n| at the chosen order is the model's own N_eff·log_det_r: N_eff and the
        # parameter count the script uses are Rust's.
        fit = r.fit[r.order - 1]
        assert math.isclose(fit, r.n_eff * r.log_det_r, rel_tol=1e-6), (case, fit, r.log_det_r)
        # Scored with BIC's price, the same fit terms give Rust's BIC vector, order by order.
        u, y, _ = study.held_out(case, 200)
        by_bic = cvasoccer.identify(u, y, innovation_criterion="bic")
        assert by_bic.order_past == r.past, case  # the order is chosen on p̂'s fit by default too
        bic = np.asarray(by_bic.order_criterion)
        m, q = r.kept
        for n, (f, want) in enumerate(zip(r.fit, bic, strict=True), start=1):
            got = f + study.params(n, q, m) * math.log(r.n_eff)
            assert math.isclose(got, want, rel_tol=1e-9), (case, n, got, want)
        # The longer past is the one asked for: ⌈1.5 p̂⌉ within the search's cap.
        cap = past_cap(case.samples, m, q)
        assert r.past_at["1.5"] == min(math.ceil(1.5 * r.past), cap) >= r.past, case


def test_the_hq_price_and_the_past_cap_are_rusts() -> None:
    study = load_study()
    assert study.hannan_quinn(2.0) == 0.0  # ln ln 2 < 0: no reward for parameters
    assert math.isclose(study.hannan_quinn(1000.0), 2.0 * math.log(math.log(1000.0)))
    # 10 (p (m + q) + m + 1) samples beyond the past: q = 11, m = 2, N = 1000 allows p = 7.
    assert past_cap(1000, 2, 11) == 7
    assert past_cap(20_000, 2, 11) == 20
    # A factor of 10 asks for more: identify stops at the same cap.
    for samples in (1000, 20_000):
        u, y, _ = study.held_out(study.bs.Case(3, 11, samples, 4), 200)
        assert cvasoccer.identify(u, y, past_factor=10).lag == past_cap(samples, 2, 11), samples
        if samples == 1000:  # there 10 p̂ is beyond the cap, which binds
            assert 10 * cvasoccer.identify(u, y).lag > past_cap(samples, 2, 11)


def test_hq_finds_the_weak_eighth_mode_bic_misses_and_predicts_better() -> None:
    # bench_sippy.py --random 20 --seed 12, its (n = 8, q = 5, N = 2000) case: BIC, the rule
    # before HQ, took 7 (as SIPPY did), 9 nats short of its penalty for the eighth mode.
    study = load_study()
    u, y, held_out_delta = study.held_out(study.bs.Case(8, 5, 2000, 1639872393), 20_000)
    delta = {}
    for rule in ("hq", "bic"):
        model = cvasoccer.identify(u, y, innovation_criterion=rule)
        delta[rule] = (model.order, held_out_delta(model))
    assert cvasoccer.identify(u, y).order == 8
    assert delta["hq"][0] == 8 and delta["bic"][0] == 7, delta
    # The right order predicts held-out data closer to the true predictor (0.065 against 0.095).
    assert delta["hq"][1] < delta["bic"][1] - 0.02, delta


def test_a_past_factor_is_an_explicit_longer_past_and_predicts_better_on_a_short_record() -> None:
    # bench_sippy.py --random 20 --seed 13, its (n = 2, q = 4, N = 1000) case: the VARX past of 6
    # truncates a predictor whose A - KC has spectral radius 0.93 (Δ 0.069 against SIPPY's 0.056).
    study = load_study()
    u, y, delta = study.held_out(study.bs.Case(2, 4, 1000, 2058295043), 20_000)
    base = cvasoccer.identify(u, y, short_record=0)
    longer = cvasoccer.identify(u, y, past_factor=1.5, short_record=0)
    assert (base.lag, longer.lag) == (6, 9)
    # The order is chosen on p-hat's fit, and the longer past keeps its horizon: the same model
    # as an explicit past of 9 with the horizon of 6 (to rounding: the VARX search reshaped first).
    assert longer.order_past == base.order_past == 6
    assert longer.horizon == base.horizon == 6
    explicit = cvasoccer.identify(u, y, past=9, horizon=6)
    assert math.isclose(delta(longer), delta(explicit), rel_tol=1e-9)
    assert longer.order == base.order == explicit.order == 2
    # A record this short (N = 1000 <= short_record) gets the factor 1.5 by default, bit for bit.
    default = cvasoccer.identify(u, y)
    assert default.lag == 9 and delta(default) == delta(longer)
    assert np.array_equal(default.K, longer.K)
    assert delta(longer) < delta(base) - 0.005, (delta(longer), delta(base))
    assert delta(longer) < 0.0564  # below SIPPY's own Δ on this record (0.0548)
    for bad in (0.5, 11.0, float("nan")):
        with pytest.raises(cvasoccer.InvalidInputError, match="past_factor"):
            cvasoccer.identify(u, y, past_factor=bad)
        with pytest.raises(cvasoccer.InvalidInputError, match="short_past_factor"):
            cvasoccer.identify(u, y, short_past_factor=bad)
