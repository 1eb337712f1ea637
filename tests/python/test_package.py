import re

import cvasoccer


def test_version_matches_crate() -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+", cvasoccer.__version__)


def test_error_hierarchy() -> None:
    assert issubclass(cvasoccer.ShapeError, ValueError)
    assert issubclass(cvasoccer.ShapeError, cvasoccer.CvaSoccerError)
    assert issubclass(cvasoccer.TooFewSamplesError, cvasoccer.InvalidInputError)
    assert not issubclass(cvasoccer.InternalError, ValueError)
