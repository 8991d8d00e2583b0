"""A design singular at a verified pose is no optimum, whatever a cost finite there says of it."""

import numpy as np

from stewart_opt.bench.baseline import numpy_poses
from stewart_opt.model.workspace import Workspace
from stewart_opt.nlp.problems.problem import Gauge, Variable
from stewart_opt.nlp.workspace.solver import WorkspaceSolver

#: Fig. 4 (b) of the paper: singular at yaw 90 deg whatever zp (b2 = 0 puts the platform's joints in pairs).
FIG4_B = [2.0, 0.7321, 1.7321, 0.0, 1.0]


def test_the_conditioning_index_at_a_singular_design_is_a_failure_naming_the_pose():
    variables = {name: Variable(value, value) for name, value in zip(("a1", "a2", "b1", "b2"), FIG4_B)}
    variables["zp"] = Variable(0.5, 2.0)
    solver = WorkspaceSolver(
        "conditioning_index", Workspace(rotation_deg={"yaw": (80.0, 100.0)}), variables=variables, gauge=Gauge("none")
    )
    result = solver.solve(FIG4_B, "fig4b")
    assert result.objective is not None and np.isfinite(result.objective)  # the cost itself stays finite
    assert not result.success
    assert result.failure.startswith("singular design: M is singular at 1 of the"), result.failure
    assert "yaw 90" in result.failure
    # independently: M by numpy at the returned design and that pose has sigma_min / sigma_max at rounding
    design = np.array([result.design[name] for name in ("a1", "a2", "b1", "b2", "zp")])
    M = numpy_poses(design, np.array([[0.0, 0.0, 0.0, 0.0, 0.0, np.pi / 2]]))[0]
    sigma = np.linalg.svd(M[0], compute_uv=False)
    assert sigma[-1] / sigma[0] < 1e-12
