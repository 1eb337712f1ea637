"""The README's Python tour runs as written."""

from __future__ import annotations

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_tour_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README has a Python tour"
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)  # noqa: S102
    model = namespace["model"]
    assert getattr(model, "order") == 2
    result = namespace["result"]
    assert isinstance(result, dict) and 0.0 <= result["success_rate"] <= 1.0
    tracker, state, baseline = namespace["tracker"], namespace["state"], namespace["baseline"]
    assert getattr(state, "shape") == (getattr(tracker, "dim"),)
    # The baseline: the ball's 4 features and the goal's centre and area, each with a flag.
    assert getattr(baseline, "shape") == (4 + 1 + 3 + 1,)
