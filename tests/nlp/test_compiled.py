"""Compiled NLP functions: same results as the interpreted ones, cached across builds and
processes, keyed by structure (not bounds), and a fallback with a notice without a compiler."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.nlp import compiled
from stewart_opt.nlp.problems.problem import Gauge, Variable, build_problem
from stewart_opt.nlp.solvers.solve import Solver

STARTS = [np.array(s) for s in ((2.0, 0.7, 1.7, 0.1, 1.0), (3.464, 0.0, 1.732, 0.0, 1.732), (1.3, 0.4, 0.7, 0.9, 1.1))]
needs_compiler = pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None, reason="no C compiler")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One cache folder for the module, so the library is compiled once."""
    folder = tmp_path_factory.mktemp("cache")
    saved = os.environ.get(compiled.CACHE_ENV)
    os.environ[compiled.CACHE_ENV] = str(folder)
    yield folder
    if saved is None:
        del os.environ[compiled.CACHE_ENV]
    else:
        os.environ[compiled.CACHE_ENV] = saved


@pytest.fixture(scope="module")
def compiled_solver(cache):
    return Solver(build_problem("condition_number"), jit=True)


def _same(a, b):
    assert a.status == b.status and a.success == b.success and a.iterations == b.iterations
    assert a.objective == pytest.approx(b.objective, rel=1e-12)
    assert np.allclose(list(a.design.values()), list(b.design.values()), rtol=0, atol=1e-12)


@needs_compiler
def test_compiled_and_interpreted_give_the_same_results(compiled_solver, cache):
    assert compiled_solver.build.compiled and compiled_solver.build.library.parent == cache
    interpreted = Solver(build_problem("condition_number"), jit=False)
    assert not interpreted.build.compiled
    for start in STARTS:
        ours, theirs = compiled_solver.solve(start), interpreted.solve(start)
        _same(ours, theirs)
        assert ours.success
    # only finished libraries are left (the first attempt's, and a retry's if a start needed
    # one): the build folders and partial files are gone
    names = sorted(p.name for p in cache.iterdir())
    assert compiled_solver.build.library.name in names
    assert all(name.startswith("design_condition_number_") and name.endswith((".so", ".so.sha256")) for name in names)


@needs_compiler
def test_a_second_build_and_another_process_hit_the_cache(compiled_solver, cache):
    library = compiled_solver.build.library
    stamp = library.stat().st_mtime_ns
    again = Solver(build_problem("condition_number"), jit=True)
    assert again.build.cached and again.build.compile_s == 0.0 and again.build.library == library
    # jit=None (the default) uses the cached library too
    assert Solver(build_problem("condition_number")).build.library == library
    script = (
        "from stewart_opt.nlp.problems.problem import build_problem; from stewart_opt.nlp.solvers.solve import Solver; "
        "s = Solver(build_problem('condition_number'), jit=True); "
        "print(s.build.cached, s.build.library, s.solve([2.0, 0.7, 1.7, 0.1, 1.0]).objective)"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    cached, path, value = out.stdout.split()
    assert cached == "True" and path == str(library) and library.stat().st_mtime_ns == stamp
    assert float(value) == pytest.approx(compiled_solver.solve(STARTS[0]).objective, rel=1e-12)


@needs_compiler
def test_bounds_and_fixed_values_are_inputs_of_the_library(compiled_solver):
    # a tighter bound on a1: same structure, so the same library; the bound must still hold
    variables = {"a1": Variable(0.0, 1.5)}
    tight = Solver(build_problem("condition_number", variables), jit=True)
    assert tight.build.cached and tight.build.library == compiled_solver.build.library
    reference = Solver(build_problem("condition_number", variables), jit=False)
    for start in STARTS:
        ours = tight.solve(start)
        _same(ours, reference.solve(start))
        assert ours.design["a1"] <= 1.5 + 1e-9
    # fixed values are parameters: two fixed heights share one library and give their own optimum
    results = []
    for zp in (1.0, 2.0):
        fixed = {"a2": Variable(0.0, 0.0), "zp": Variable(zp, zp)}
        problem = build_problem("min_singular_value", fixed, gauge=Gauge("none"))
        solver = Solver(problem, jit=True)
        results.append((solver.build, solver.solve(STARTS[0])))
        _same(results[-1][1], Solver(problem, jit=False).solve(STARTS[0]))
        assert results[-1][1].design["zp"] == zp and results[-1][1].design["a2"] == 0.0
    assert results[0][0].key == results[1][0].key and results[1][0].cached


def test_the_key_ignores_bound_values_but_follows_the_structure():
    def key(*args, **kwargs):
        return compiled.structure_key(build_problem(*args, **kwargs).nlp)

    default = key("condition_number")
    assert key("condition_number", {n: Variable(0.1, 7.0) for n in DESIGN_NAMES}) == default
    assert key("condition_number", gauge=Gauge("platform_radius", 3.0)) == default
    fixed = {"zp": Variable(1.0, 1.0)}
    assert key("condition_number", fixed, gauge=Gauge("none")) == key(
        "condition_number", {"zp": Variable(2.5, 2.5)}, gauge=Gauge("none")
    )
    others = [
        key("determinant"),
        key("condition_number", {"a2": Variable(0.0, 0.0)}),
        key("condition_number", three_points=ThreePoints(joints=(2, 4, 6))),
        key("condition_number", psd_method="cholesky"),
        key("condition_number", fixed, gauge=Gauge("none")),
    ]
    assert len({default, *others}) == len(others) + 1
    # the IPOPT options that change which functions are generated are part of the key
    problem = build_problem("condition_number")
    exact = {"ipopt": {"hessian_approximation": "exact"}}
    assert compiled.structure_key(problem.nlp, exact) != compiled.structure_key(
        problem.nlp, {"ipopt": {"hessian_approximation": "limited-memory"}}
    )
    assert compiled.structure_key(problem.nlp, exact) == compiled.structure_key(
        problem.nlp, {"ipopt": {"hessian_approximation": "exact", "tol": 1e-3}}
    )


def test_without_a_compiler_the_solver_is_interpreted_after_a_notice(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(compiled.CACHE_ENV, str(tmp_path / "empty"))
    monkeypatch.setenv(compiled.COMPILER_ENV, str(tmp_path / "no-such-cc"))
    monkeypatch.setattr(compiled, "_noticed", set())
    problem = build_problem("condition_number")
    solvers = [Solver(problem, jit=True), Solver(problem, jit=True)]
    notice = capsys.readouterr().err.strip().splitlines()
    assert len(notice) == 1 and "no C compiler" in notice[0]  # once per process
    assert not any(s.build.compiled for s in solvers) and not (tmp_path / "empty").exists()
    _same(solvers[0].solve(STARTS[0]), Solver(problem, jit=False).solve(STARTS[0]))


def test_a_failing_compiler_falls_back_too(tmp_path, monkeypatch, capsys):
    failing = shutil.which("false")
    if failing is None:
        pytest.skip("no `false` program")
    monkeypatch.setenv(compiled.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv(compiled.COMPILER_ENV, failing)
    monkeypatch.setattr(compiled, "_noticed", set())
    solver = Solver(build_problem("min_singular_value"), jit=True)
    notice = capsys.readouterr().err.strip().splitlines()
    assert len(notice) == 1 and "compiling the NLP failed" in notice[0]
    assert not solver.build.compiled and list((tmp_path / "cache").iterdir()) == []
    assert solver.solve(STARTS[0]).success


def _kernel(name):
    import casadi as ca

    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [ca.sin(x) * x[0], ca.jacobian(ca.sin(x) * x[0], x)])


@pytest.mark.skipif(compiled.find_compiler() is None, reason="no C compiler")
def test_a_compiled_function_is_cached_on_disk_and_agrees(tmp_path, monkeypatch):
    monkeypatch.setenv(compiled.CACHE_ENV, str(tmp_path))
    function = _kernel("kernel_cached")
    loaded = compiled.compiled_function(function)
    assert loaded is not function and len(list(tmp_path.glob("kernel_cached_*.so"))) == 1
    point = np.array([0.3, -1.2, 2.0])
    for ours, theirs in zip(loaded(point), function(point)):
        np.testing.assert_array_equal(np.array(ours), np.array(theirs))
    assert compiled.compiled_function(_kernel("kernel_cached")) is loaded  # once per process


def test_without_a_compiler_the_function_stays_interpreted(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(compiled.CACHE_ENV, str(tmp_path))
    monkeypatch.setenv(compiled.COMPILER_ENV, str(tmp_path / "no_such_cc"))
    function = _kernel("kernel_interpreted")
    assert compiled.compiled_function(function) is function
    assert "stays interpreted" in capsys.readouterr().err and not list(tmp_path.glob("*.so"))
