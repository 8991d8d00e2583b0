"""One Solver (or WorkspaceSolver) shared by several threads: its solves wait for each other
instead of crashing the interpreter (two IPOPT solves at once in one solver's work arrays end
in SIGSEGV or "double free"), and give what serial solves give. Run in a subprocess, so that a
crash fails the test instead of ending pytest."""

import json
import subprocess
import sys

import pytest
import reference

SCRIPT = r"""
import json, sys, threading
import numpy as np
import stewart_opt as so
from stewart_opt.nlp import WorkspaceSolver
from stewart_opt.model.workspace import Workspace

kind = sys.argv[1]
rng = np.random.default_rng(5)
if kind == "neutral":
    make = lambda: so.Solver(so.build_problem("condition_number"))
    starts = rng.uniform(0.5, 3.0, size=(12, 5))
else:
    box = Workspace(translation={"z": (-0.1, 0.1)}, rotation_deg={"yaw": (-5.0, 5.0)}, verify_grid=3)
    make = lambda: WorkspaceSolver("conditioning_index", box)
    guesses = np.array([[2.0, 0.5, 1.5, 0.5, 1.2], [2.5, 0.4, 1.6, 0.3, 1.5], [1.8, 0.6, 1.4, 0.6, 1.0]])
    starts = np.vstack([guesses, guesses * rng.uniform(0.9, 1.1, size=(3, 5))])

def record(result):
    return {"x": result.design, "fun": result.objective, "success": result.success, "status": result.status}

alone = make()  # a solver of its own, used from this thread only
serial = [record(alone.solve(s, f"s{i}")) for i, s in enumerate(starts)]
shared = make()
rounds = []
for _ in range(2):
    out = {}
    def work(first):
        for i in range(first, len(starts), 3):
            out[i] = record(shared.solve(starts[i], f"s{i}"))
    threads = [threading.Thread(target=work, args=(k,)) for k in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    rounds.append([out[i] for i in range(len(starts))])
print(json.dumps({"serial": serial, "threaded": rounds}))
"""


@pytest.mark.parametrize("kind", ["neutral", "workspace"])
def test_a_solver_shared_by_three_threads_gives_the_serial_results(kind):
    done = subprocess.run([sys.executable, "-c", SCRIPT, kind], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-500:]}"
    result = json.loads(done.stdout)
    serial = result["serial"]
    assert sum(r["success"] for r in serial) >= len(serial) // 2
    for threaded in result["threaded"]:
        # the same solves, whichever thread ran them: same status, design and value
        assert threaded == serial
    if kind == "neutral":
        # and the values are cond(M) of the returned designs by an independent numpy SVD
        for r in serial:
            if r["success"]:
                sigma = reference.singular_values([r["x"][n] for n in ("a1", "a2", "b1", "b2", "zp")])
                assert r["fun"] == pytest.approx(sigma[0] / sigma[-1], rel=1e-9)
