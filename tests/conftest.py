"""One Taichi runtime per pytest session; shared scene factories."""
import os

import numpy as np
import pytest

os.environ.setdefault("DEMLAB_PROGRESS", "0")


@pytest.fixture(scope="session", autouse=True)
def taichi_runtime():
    """ti.init exactly once (demlab.runtime is the only caller of ti.init)."""
    from demlab import runtime
    runtime.init("cpu")
    yield
    # engines are pooled; nothing to tear down per test


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(12345)
