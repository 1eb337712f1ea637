"""scripts/order_study.py: the penalty table scores other criteria on the identification's own fits."""

from __future__ import annotations

import importlib.util
import math
import os
import sys
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


def load_study() -> ModuleType:
    """The script as a module (it sets thread-count variables on import: restored here)."""
    saved = dict(os.environ)
    sys.path.insert(0, str(SCRIPTS))
    try:
        spec = importlib.util.spec_from_file_location("order_study", SCRIPTS / "order_study.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["order_study"] = module
        spec.loader.exec_module(module)
        return module
    finally:
        sys.path.remove(str(SCRIPTS))
        os.environ.clear()
        os.environ.update(saved)


def test_hq_on_the_recovered_fit_terms_is_the_identifications_own_order() -> None:
    study = load_study()
    cases = study.bs.random_cases(4, 5)
    for case in cases:
        r = study.run_case(case, [1.5], val_samples=3000)
        # N_eff·ln|R̂_n| recovered from `order_criterion`: HQ on it is the order identify chose.
        assert study.pick(r, study.hannan_quinn) == r.order, case
        assert r.order_at["1"] == r.order
        # Lighter penalties never take smaller orders on the same fits.
        assert study.pick(r, lambda n: 2.0) >= r.order >= study.pick(r, math.log)
        assert all(math.isfinite(d) for d in r.delta.values())
        # The longer past is at least the VARX order and within the search's cap.
        assert r.past <= study.past_cap(case.samples, 2, case.q)


def test_the_past_cap_is_the_searchs() -> None:
    study = load_study()
    # 10 (p (m + q) + m + 1) samples beyond the past: q = 11, m = 2, N = 1000 allows p = 7.
    assert study.past_cap(1000, 2, 11) == 7
    assert study.past_cap(20_000, 2, 11) == 20


def test_hq_finds_the_weak_eighth_mode_bic_misses_and_predicts_better() -> None:
    # bench_sippy.py --random 20 --seed 12, its (n = 8, q = 5, N = 2000) case: BIC, the rule
    # before HQ, took 7 (as SIPPY did), 9 nats short of its penalty for the eighth mode.
    import cvasoccer
    import numpy as np

    study = load_study()
    bs = study.bs
    rng = np.random.default_rng(1639872393)
    system = bs.random_system(8, 5, bs.INPUTS, rng)
    u, y = bs.record(system, 2000, rng)
    u_val, y_val = bs.record(system, 20_000, rng)
    s = system
    truth = bs.error_log_det(y_val, bs.one_step_predictions(s.a, s.b, s.c, s.d, s.k, u_val, y_val))
    delta = {}
    for rule in ("hq", "bic"):
        model = cvasoccer.identify(u, y, innovation_criterion=rule)
        yhat = np.asarray(model.predict(u_val, y_val, steps=1), dtype=np.float64)
        delta[rule] = (model.order, bs.error_log_det(y_val, yhat) - truth)
    assert cvasoccer.identify(u, y).order == 8
    assert delta["hq"][0] == 8 and delta["bic"][0] == 7, delta
    # The right order predicts held-out data closer to the true predictor (0.065 against 0.095).
    assert delta["hq"][1] < delta["bic"][1] - 0.02, delta
