# stewart_opt first: before numpy loads it sets one BLAS thread and pins OpenBLAS's kernels (see its
# __init__), so results depend neither on the thread count nor on the CPU
import stewart_opt  # noqa: F401, I001

import numpy as np
import pytest

FIG4 = {
    "a": [3.464, 0.0, 1.732, 0.0, 1.732],
    "b": [2.0, 0.7321, 1.7321, 0.0, 1.0],
    "c": [2.4495, 0.0, 1.414, 0.518, 1.0],
}


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)
