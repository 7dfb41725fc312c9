import pytest
import wbc.robots


@pytest.fixture(scope="session")
def justin():
    return wbc.robots.load("justin")
