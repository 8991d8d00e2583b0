import os

# as stewart_opt/__init__.py does, before numpy loads: results must not depend on the BLAS thread count
for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(name, "1")
import stewart_opt  # noqa: E402,F401  (pins the OpenBLAS kernel before numpy loads, see its __init__)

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
