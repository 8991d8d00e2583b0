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
"""

from __future__ import annotations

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

#: Environment variable naming the cache folder (default ~/.cache/stewart_opt).
CACHE_ENV = "STEWART_OPT_CACHE"
#: Environment variable naming the C compiler (default gcc, then cc).
COMPILER_ENV = "CC"
#: -O1: as fast as -O2 on these functions at a fraction of the compile time (docs/formulation.md);
#: no floating-point contraction, so compiled and interpreted evaluations agree to the last bit.
FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
#: Bumped when the way libraries are generated changes, so old cache entries are not reused.
FORMAT = "1"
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
    digest = hashlib.sha256()
    for part in (FORMAT, ca.__version__, " ".join(FLAGS), repr(sorted(chosen.items())), function.serialize()):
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
    folder = cache_dir()
    library = folder / f"{name}_{key}.so"
    if library.is_file():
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
    (built under a temporary name in its folder); None, or the first line of why it failed."""
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build_") as work:
            generator = ca.CodeGenerator(name, {"with_header": False})
            for function in functions:
                generator.add(function)
            source = generator.generate(work + os.sep)
            partial = Path(work) / f"{name}.so"
            subprocess.run(
                [compiler, *FLAGS, source, "-o", str(partial), "-lm"], check=True, capture_output=True, text=True
            )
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


def compiled_function(function: ca.Function) -> ca.Function:
    """`function` compiled to C and loaded as an external, the library cached on disk under a
    hash of the function (once per process after that); `function` itself, after a one-line
    notice, without a compiler or when compiling fails. Same inputs and outputs."""
    digest = hashlib.sha256()
    for part in (FORMAT, ca.__version__, " ".join(FLAGS), function.serialize()):
        digest.update(part.encode())
        digest.update(b"\0")
    name = function.name()
    key = f"{name}_{digest.hexdigest()[:32]}"
    if key in _functions:
        return _functions[key]
    folder = cache_dir()
    library = folder / f"{key}.so"
    if not library.is_file():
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
