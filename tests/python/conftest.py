import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hypothesis import settings

# Property-based tests: a fixed, bounded set of examples in `make test` (the same on every run);
# `make fuzz` runs many more, freshly drawn.
settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.register_profile("fuzz", max_examples=3000, deadline=None)
settings.load_profile(os.environ.get("CVASOCCER_HYPOTHESIS", "ci"))
