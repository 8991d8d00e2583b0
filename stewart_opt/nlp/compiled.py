"""Compiled NLP functions, paid once per problem structure.

`nlpsol(name, nlp, options)` builds IPOPT on C code for the NLP's functions (objective,
constraints and the derivatives IPOPT asks for, from casadi's `generate_dependencies`),
compiled with the machine's C compiler into a shared library. The library is cached on disk
(`cache_dir()`) under a hash of the NLP's expressions (`structure_key`): the cost, the free
variables, the three points, the pose count and the constraint set change the expressions,
while bounds, fixed design values and the gauge value are solver inputs (lbx, ubx, lbg, ubg,
p), so one library serves them all, across runs and processes. Without a compiler, or when
compilation fails, the solver runs on CasADi's interpreted functions after a one-line notice
on stderr. `compiled_function` does the same for one Function (numeric kernels that are
called from Python, such as the per-pose matrix derivatives of extreme_rows.py).

A library is loaded only from a folder and a file of this user's that group and others cannot
write, and only when its SHA-256 is the one recorded beside it at its build (cache_trust.py).
A refused library is compiled again (or the solver is interpreted), after a one-line notice;
a cache folder that is not private is not used at all: libraries are then compiled into a
private temporary folder of this process.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .cache_trust import folder_problem, library_problem, make_private_folder, sha256_of, write_manifest

#: Environment variable naming the cache folder (default ~/.cache/stewart_opt).
CACHE_ENV = "STEWART_OPT_CACHE"
#: Environment variable naming the C compiler (default gcc, then cc).
COMPILER_ENV = "CC"
#: -O1: as fast as -O2 on these functions at a fraction of the compile time (docs/formulation.md);
#: no floating-point contraction, so compiled and interpreted evaluations agree to the last bit.
FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
#: Bumped when the way libraries are generated changes, so old cache entries are not reused.
FORMAT = "2"
#: IPOPT options that change which functions the solver needs (so they are part of the key).
_FUNCTION_OPTIONS = ("hessian_approximation",)

_noticed: set[str] = set()


@dataclass(frozen=True)
class Build:
    """How a solver's functions were provided: a cached or fresh library, or interpreted.

    compile_s: C generation and compilation (s), 0 when the library came from the cache.
    """

    key: str
    library: Path | None
    cached: bool
    compile_s: float
    notice: str = ""

    @property
    def compiled(self) -> bool:
        return self.library is not None


def cache_dir() -> Path:
    """The folder holding compiled libraries: $STEWART_OPT_CACHE, else ~/.cache/stewart_opt."""
    folder = os.environ.get(CACHE_ENV)
    if folder:
        return Path(folder).expanduser()
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "stewart_opt"


_private: Path | None = None


def cache_folder() -> Path:
    """`cache_dir()` when libraries may be loaded from it (it is this user's and private, or does
    not exist yet); else, after a one-line notice, a private temporary folder of this process's
    (mode 0o700, removed at exit)."""
    global _private
    folder = cache_dir()
    problem = folder_problem(folder)
    if problem is None:
        return folder
    notice(
        f"{problem}: no library is loaded from it (make it private, or set {CACHE_ENV});"
        " libraries are compiled into a private folder of this process instead"
    )
    if _private is None or not _private.is_dir():
        _private = Path(tempfile.mkdtemp(prefix="stewart_opt-"))
        atexit.register(shutil.rmtree, _private, ignore_errors=True)
    return _private


def _loadable(library: Path, instead: str) -> bool:
    """Whether `library` is in the cache and may be loaded; one that is there but refused (not
    private, not this user's, no manifest or another hash) is noticed once, with what is done `instead`."""
    if not os.path.lexists(library):  # (a manifest alone: another process is placing its library)
        return False
    problem = library_problem(library)
    if problem:
        notice(f"not loading {problem}; {instead}")
    return problem is None


def find_compiler() -> str | None:
    """Path of the C compiler ($CC, else gcc, else cc), or None when there is none."""
    names = [os.environ[COMPILER_ENV]] if os.environ.get(COMPILER_ENV) else ["gcc", "cc"]
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


def structure_key(nlp: dict, options: dict | None = None) -> str:
    """Hex hash of the NLP's expressions (x, p -> f, g), the IPOPT options that decide which
    functions are generated, casadi's version and the compiler flags; bounds are not in it."""
    function = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    ipopt = dict((options or {}).get("ipopt", {}))
    chosen = {k: str(ipopt[k]) for k in _FUNCTION_OPTIONS if k in ipopt}
    return _digest(repr(sorted(chosen.items())), function.serialize())


def _digest(*parts: str) -> str:
    """32 hex digits of SHA-256 over the library format, casadi's version, the flags and `parts`."""
    digest = hashlib.sha256()
    for part in (FORMAT, ca.__version__, " ".join(FLAGS), *parts):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()[:32]


def notice(text: str) -> None:
    """A one-line notice on stderr, once per process."""
    # once per process and reason: a run builds many solvers
    if text not in _noticed:
        _noticed.add(text)
        print(f"stewart_opt: {text}", file=sys.stderr)


def compiled_library(name: str, nlp: dict, options: dict, compile_missing: bool = True) -> Build:
    """The cached shared library of the NLP's functions; compiled now if it is not cached and
    `compile_missing`, else (or without a compiler, or if compiling fails) a Build without one.

    Writes are atomic (compiled under a temporary name in the cache folder, then renamed), so
    processes building the same structure at once never see a partial file. RuntimeError if
    IPOPT rejects the options.
    """
    key = structure_key(nlp, options)
    library = cache_folder() / f"{name}_{key}.so"
    if _loadable(library, "compiling it again" if compile_missing else "solving with interpreted functions"):
        return Build(key, library, True, 0.0)
    if not compile_missing:
        return Build(key, None, False, 0.0)
    compiler = find_compiler()
    if compiler is None:
        return Build(key, None, False, 0.0, "no C compiler found (set CC); solving with interpreted functions")
    began = time.perf_counter()
    interpreted = ca.nlpsol(name, "ipopt", nlp, options)  # raises on options IPOPT rejects
    # the oracle nlp: (x, p) -> (f, g), then nlp_f, nlp_g and the derivatives IPOPT calls
    functions = [interpreted.oracle()] + [interpreted.get_function(f) for f in interpreted.get_function()]
    failed = _build_library(name, functions, library, compiler)
    if failed:
        return Build(key, None, False, 0.0, f"compiling the NLP failed ({failed}); solving with interpreted functions")
    return Build(key, library, False, time.perf_counter() - began)


def _build_library(name: str, functions: list[ca.Function], library: Path, compiler: str) -> str | None:
    """Generate C for `functions`, compile it and move the library to `library` atomically
    (built under a temporary name in its folder, its manifest written first); None, or the first
    line of why it failed. A missing folder is created with mode 0o700."""
    try:
        make_private_folder(library.parent)
        with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build_") as work:
            generator = ca.CodeGenerator(name, {"with_header": False})
            for function in functions:
                generator.add(function)
            source = generator.generate(work + os.sep)
            partial = Path(work) / f"{name}.so"
            subprocess.run(
                [compiler, *FLAGS, source, "-o", str(partial), "-lm"], check=True, capture_output=True, text=True
            )
            os.chmod(partial, 0o700)  # whatever the umask: a library others may write is refused
            # the manifest before the library: a library in place always has its hash beside it
            write_manifest(library, sha256_of(partial))
            os.replace(partial, library)
    except (OSError, subprocess.CalledProcessError) as error:
        detail = (getattr(error, "stderr", "") or str(error)).strip()
        return detail.splitlines()[0] if detail else type(error).__name__
    return None


def nlpsol(name: str, nlp: dict, options: dict, compiled: bool | None = None) -> tuple[ca.Function, Build]:
    """IPOPT for `nlp` (casadi.nlpsol) and how its functions were built.

    compiled: True = on compiled functions (compiled now and cached if needed), None = on the
    cached library if there is one, else interpreted; False = interpreted. Without a compiler
    or when compiling fails, interpreted after a one-line notice on stderr. RuntimeError if
    IPOPT rejects the options.
    """
    if compiled is False:
        return ca.nlpsol(name, "ipopt", nlp, options), Build("", None, False, 0.0)
    build = compiled_library(name, nlp, options, compile_missing=compiled is True)
    if build.library is None:
        if build.notice:
            notice(build.notice)
        return ca.nlpsol(name, "ipopt", nlp, options), build
    return ca.nlpsol(name, "ipopt", str(build.library), options), build


_functions: dict[str, ca.Function] = {}


def function_key(function: ca.Function) -> str:
    """`<name>_<hash>`, the stem of `function`'s library: its name and a hash of the function,
    casadi's version and the compiler flags."""
    return f"{function.name()}_{_digest(function.serialize())}"


def compiled_function(function: ca.Function) -> ca.Function:
    """`function` compiled to C and loaded as an external, the library cached on disk under a
    hash of the function (once per process after that); `function` itself, after a one-line
    notice, without a compiler or when compiling fails. Same inputs and outputs."""
    name, key = function.name(), function_key(function)
    if key in _functions:
        return _functions[key]
    library = cache_folder() / f"{key}.so"
    if not _loadable(library, "compiling it again"):
        compiler = find_compiler()
        if compiler is None:
            notice(f"no C compiler found (set CC); {name} stays interpreted")
            return function
        failed = _build_library(name, [function], library, compiler)
        if failed:
            notice(f"compiling {name} failed ({failed}); it stays interpreted")
            return function
    _functions[key] = ca.external(name, str(library))
    return _functions[key]
