import os

import pytest

import swarmnav


@pytest.fixture(scope="session")
def open_result():
    return swarmnav.simulate("open", controller="direct", seed=3)


@pytest.fixture(autouse=True, scope="session")
def _compiled_cli_runs():
    """CLI runs in tests compile (``--jit always``) unless a test asks otherwise: the interpreted
    first run starts a background compilation, which tests of it (test_tiers.py) handle."""
    previous = os.environ.get("SWARMNAV_JIT")
    os.environ["SWARMNAV_JIT"] = "always"
    yield
    if previous is None:
        os.environ.pop("SWARMNAV_JIT", None)
    else:
        os.environ["SWARMNAV_JIT"] = previous
