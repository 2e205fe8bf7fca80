import pytest


@pytest.fixture(scope="session", autouse=True)
def quiet_warp():
    """Initialise warp once, without its start-up banner."""
    from aerowarp.warp_setup import wp

    wp.init()
    yield
