import os

import pytest

os.environ.setdefault("WARP_CACHE_PATH", os.path.join(os.path.expanduser("~"), ".cache", "warp"))


@pytest.fixture(scope="session", autouse=True)
def quiet_warp():
    import warp as wp

    wp.config.quiet = True
    wp.init()
    yield
