import warnings

import pytest


@pytest.fixture(autouse=True)
def _quiet_gymnasium_advice():
    # check_env advises normalised, bounded spaces; twinlab's spaces are the plants' own
    # physical units and limits, on purpose.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*(normalized|infinity|spec).*")
        yield
