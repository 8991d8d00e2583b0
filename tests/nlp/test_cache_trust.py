"""The compiled-code cache loads only this user's private libraries whose bytes are those of
their build: a library planted in a group-writable folder, one owned by another uid or writable
by others, and one whose bytes changed after its build are never loaded.

Every case plants a real, loadable library that computes something else (cos where the kernel
has sin) under the kernel's name; had it been loaded, the values would be cos's."""

import os
import stat

import casadi as ca
import numpy as np
import pytest

from stewart_opt.nlp import cache_trust, compiled
from stewart_opt.nlp.problems.problem import build_problem
from stewart_opt.nlp.solvers.solve import Solver

pytestmark = pytest.mark.skipif(compiled.find_compiler() is None, reason="no C compiler")

POINT = np.array([0.3, -1.2, 2.0])
#: a uid that is not this process's (the tests run as root, who may give files away)
OTHER_UID = 12345


def _kernel(name, wave):
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [wave(x) * x[0]])


def _expected(wave):
    return wave(POINT) * POINT[0]  # numpy, not CasADi


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder (not created yet), no library loaded in this process, notices anew."""
    folder = tmp_path / "cache"
    monkeypatch.setenv(compiled.CACHE_ENV, str(folder))
    monkeypatch.setattr(compiled, "_functions", {})
    monkeypatch.setattr(compiled, "_noticed", set())
    monkeypatch.setattr(compiled, "_private", None)
    return folder


_names = iter(range(10**6))


def _fresh_name(stem):
    """A kernel name new to this process (nothing loaded under it yet)."""
    return f"{stem}_{next(_names)}"


def _build(name, wave, cache):
    """Compile a kernel computing `wave` (numpy's sin or cos) to where `name`'s sin kernel's
    library goes in `cache`, manifest and all, without loading it: the library's path."""
    library = cache / f"{compiled.function_key(_kernel(name, ca.sin))}.so"
    function = _kernel(name, ca.sin if wave is np.sin else ca.cos)
    assert compiled._build_library(name, [function], library, compiled.find_compiler()) is None
    return library


@pytest.fixture
def planted(cache):
    """(kernel name, its library in the cache): a library that computes cos where the sin kernel's
    goes, with a manifest that records its bytes, as whoever could write there could plant it."""
    name = _fresh_name("kernel_planted")
    return name, _build(name, np.cos, cache)


def _loaded(path):
    """Whether the shared library at `path` is mapped into this process."""
    with open("/proc/self/maps") as maps:
        return any(line.rstrip().endswith(str(path)) for line in maps)


def _evaluate(name):
    return np.array(compiled.compiled_function(_kernel(name, ca.sin))(POINT)).ravel()


def test_a_planted_library_with_a_matching_manifest_in_a_private_folder_is_loaded(planted):
    # the control: with everything in order the planted cos library is what runs, so each
    # refusal below is seen in the values
    name, library = planted
    np.testing.assert_allclose(_evaluate(name), _expected(np.cos), rtol=1e-14)
    assert _loaded(library)


def test_a_library_in_a_group_writable_folder_is_not_loaded(planted, cache, capsys):
    name, library = planted
    os.chmod(cache, 0o770)
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    assert not _loaded(library)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{cache} is writable by group or others (mode 0o770)" in err[0]
    assert "private folder" in err[0]
    # nothing is written into a folder others may write: the compiled kernel went elsewhere
    assert sorted(p.name for p in cache.iterdir()) == [library.name, library.name + ".sha256"]
    assert compiled._private is not None and stat.S_IMODE(compiled._private.stat().st_mode) == 0o700


def test_a_library_in_a_folder_of_another_uid_is_not_loaded(planted, cache, capsys):
    name, library = planted
    os.chown(cache, OTHER_UID, -1)
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    assert not _loaded(library)
    assert f"{cache} is owned by uid {OTHER_UID}" in capsys.readouterr().err


@pytest.mark.parametrize(
    "change, said",
    [
        (lambda lib: os.chown(lib, OTHER_UID, -1), f"is owned by uid {OTHER_UID}, not by this user"),
        (lambda lib: os.chmod(lib, 0o664), "is writable by group or others (mode 0o664)"),
        (lambda lib: os.chown(cache_trust.manifest_of(lib), OTHER_UID, -1), f".sha256 is owned by uid {OTHER_UID}"),
        (lambda lib: os.chmod(cache_trust.manifest_of(lib), 0o666), ".sha256 is writable by group or others"),
    ],
    ids=["library of another uid", "library writable by group", "manifest of another uid", "manifest writable"],
)
def test_a_library_or_manifest_of_another_uid_or_loose_mode_is_not_loaded(planted, capsys, change, said):
    name, library = planted
    change(library)
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not loading" in err[0] and said in err[0] and "compiling it again" in err[0]
    # compiled again in place (the folder is private): this user's file, its own hash recorded
    assert cache_trust.library_problem(library) is None and _loaded(library)


def test_a_library_whose_bytes_changed_after_its_build_is_not_loaded(cache, capsys):
    name = _fresh_name("kernel_changed")
    library = _build(name, np.sin, cache)
    # another library's bytes (the cos kernel, built elsewhere) over this one's, its manifest kept
    library.write_bytes(_build(name, np.cos, cache.parent / "elsewhere").read_bytes())
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"not loading {library} changed since its build" in err[0]


def test_a_truncated_library_or_one_without_manifest_is_not_loaded(cache, capsys):
    name = _fresh_name("kernel_truncated")
    library = _build(name, np.sin, cache)
    whole = library.read_bytes()
    library.write_bytes(whole[: len(whole) // 2])  # loading this would fail or crash the process
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    assert "changed since its build" in capsys.readouterr().err
    assert library.read_bytes() == whole  # compiled again: the same bytes (the build is deterministic)

    name = _fresh_name("kernel_no_manifest")
    library = _build(name, np.cos, cache)
    cache_trust.manifest_of(library).unlink()
    np.testing.assert_allclose(_evaluate(name), _expected(np.sin), rtol=1e-14)
    assert "has no manifest" in capsys.readouterr().err


def test_a_new_cache_folder_is_private_and_manifests_are_whole(cache):
    library = _build(_fresh_name("kernel_new"), np.sin, cache)
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    manifest = cache_trust.manifest_of(library)
    assert stat.S_IMODE(manifest.stat().st_mode) == 0o600
    # the recorded hash is the file's (hashlib here, independently of cache_trust.sha256_of)
    assert manifest.read_text() == compiled.hashlib.sha256(library.read_bytes()).hexdigest() + "\n"
    # no temporary files left behind
    assert sorted(p.name for p in cache.iterdir()) == [library.name, manifest.name]


def test_a_solver_is_interpreted_or_rebuilt_rather_than_load_a_foreign_library(cache, capsys):
    problem = build_problem("determinant")
    built = Solver(problem, jit=True).build
    assert built.compiled and built.library.parent == cache
    os.chown(built.library, OTHER_UID, -1)
    # jit=None uses the cache only: the refused library leaves the solver interpreted
    lazy = Solver(problem).build
    assert not lazy.compiled
    err = capsys.readouterr().err
    assert f"owned by uid {OTHER_UID}" in err and "solving with interpreted functions" in err
    # jit=True compiles it again, and the new one is this user's
    again = Solver(problem, jit=True).build
    assert again.compiled and not again.cached and again.library.stat().st_uid == os.geteuid()
    assert cache_trust.library_problem(again.library) is None
