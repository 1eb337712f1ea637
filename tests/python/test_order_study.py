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


def test_bic_from_the_recovered_fit_terms_is_the_identifications_own_order() -> None:
    study = load_study()
    cases = study.bs.random_cases(4, 5)
    for case in cases:
        r = study.run_case(case, [1.5], val_samples=3000)
        # N_eff·ln|R̂_n| recovered from `order_criterion`: BIC on it is the order identify chose.
        assert study.pick(r, math.log) == r.order, case
        assert r.order_at["1"] == r.order
        # AIC's lighter penalty never takes a smaller order than BIC's on the same fits.
        assert study.pick(r, lambda n: 2.0) >= r.order
        assert all(math.isfinite(d) for d in r.delta.values())
        # The longer past is at least the VARX order and within the search's cap.
        assert r.past <= study.past_cap(case.samples, 2, case.q)


def test_the_past_cap_is_the_searchs() -> None:
    study = load_study()
    # 10 (p (m + q) + m + 1) samples beyond the past: q = 11, m = 2, N = 1000 allows p = 7.
    assert study.past_cap(1000, 2, 11) == 7
    assert study.past_cap(20_000, 2, 11) == 20
