import pytest

import swarmnav


@pytest.fixture(scope="session")
def open_result():
    return swarmnav.simulate("open", controller="direct", seed=3)
