import json
import os
import zlib
from collections.abc import Callable
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest
from hypothesis import settings

# Property-based tests: a fixed, bounded set of examples in `make test` (the same on every run);
# `make fuzz` runs many more, freshly drawn.
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.register_profile("fuzz", max_examples=3000, deadline=None)
settings.load_profile(os.environ.get("CVASOCCER_HYPOTHESIS", "ci"))


Reseal = Callable[[str, Callable[[dict[str, Any]], None]], str]


@pytest.fixture
def reseal() -> Reseal:
    """``reseal(text, edit)``: the serialised snapshot ``text`` with ``edit`` applied to its state
    and the CRC-32 made to match again, so the edit reaches the checks behind the checksum."""

    def apply(text: str, edit: Callable[[dict[str, Any]], None]) -> str:
        envelope = json.loads(text)
        state = json.loads(envelope["state"])
        edit(state)
        envelope["state"] = json.dumps(state, separators=(",", ":"))
        envelope["crc32"] = zlib.crc32(envelope["state"].encode())
        return json.dumps(envelope)

    return apply
