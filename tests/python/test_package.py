import re

import cvasoccer


def test_version_matches_crate() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+", cvasoccer.__version__)


def test_error_hierarchy() -> None:
    assert issubclass(cvasoccer.ShapeError, ValueError)
    assert issubclass(cvasoccer.ShapeError, cvasoccer.CvaSoccerError)
    assert issubclass(cvasoccer.TooFewSamplesError, cvasoccer.InvalidInputError)
    assert not issubclass(cvasoccer.InternalError, ValueError)


def test_the_shared_constants_come_from_the_native_module() -> None:
    from cvasoccer import _cvasoccer
    from cvasoccer import pipeline as _state

    native = _cvasoccer.constants()
    # The paper's 7 actions (v, φ) in index order, and 23 feature names, as Rust defines them.
    assert cvasoccer.ACTIONS == ((0, 0), (1, 1), (1, 0), (1, -1), (-1, 1), (-1, 0), (-1, -1))
    assert cvasoccer.ACTIONS == tuple(tuple(a) for a in native["actions"])
    assert cvasoccer.FEATURE_NAMES == tuple(native["feature_names"])
    assert len(cvasoccer.FEATURE_NAMES) == cvasoccer.Soccer(seed=0).features(0).shape[0] == 23
    # The object blocks tile the feature vector, each followed by its visibility flag.
    starts = sorted((s.start, s.stop) for s in _state.OBJECT_SLICES.values())
    assert starts == [(0, 4), (4, 15), (15, 20)]
    assert sorted(_state.OBJECT_FLAGS.values()) == [20, 21, 22]
    for name, at in _state.OBJECT_FLAGS.items():
        assert cvasoccer.FEATURE_NAMES[at] == f"{name}_visible"
    assert _state.OBJECTS == {"shoot": ("ball", "goal", "robot"), "pass": ("ball", "robot")}
    assert (_state.FLAG_SEEN, _state.FLAG_PREDICTED, _state.FLAG_LOST) == (1.0, 0.5, 0.0)
