"""Code generation of small per-call CasADi Functions, compiled once and cached on disk.

DESIGN section 6: JIT-compiling the whole NLP produces hundreds of MB of C, but the per-call
derivative Functions of the mapped blocks (the local Hessian of one collocation interval, the
local Jacobian of one stance point) are a few thousand SX instructions each. Compiled, they
evaluate several times faster than in CasADi's virtual machine, and
:attr:`ljump.transcription.problem.NlpProblem.derivative_hook` swaps them in before mapping.

Cache: ``$LJUMP_CACHE`` or ``~/.cache/ljump``, one shared library per Function, named by the
SHA-256 of the Function's serialization, the compiler command and the CasADi version, so a
changed model or mesh compiles anew and an unchanged one loads in milliseconds. Compilation
writes to a temporary name and renames, so concurrent processes (sweep workers) never load
half-written files. Without a C compiler the Function is returned unchanged.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

#: compiler flags: -O1 compiles the ~20k-instruction local Hessians in seconds; -O2/-O3 take
#: much longer for a few percent more speed.
CFLAGS = ("-O1", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Where compiled Functions live (``$LJUMP_CACHE`` or ``~/.cache/ljump/codegen``)."""
    root = os.environ.get("LJUMP_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "ljump"
    return base / "codegen"


def compiler() -> str | None:
    """The C compiler to use (``$CC``, else gcc or cc on the PATH), or None."""
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name and shutil.which(name):
            return name
    return None


@dataclass
class CodegenStats:
    """What the hook did in this process: compiled / loaded-from-cache counts and seconds."""

    compiled: int = 0
    cached: int = 0
    compile_time: float = 0.0
    load_time: float = 0.0
    failures: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return {"compiled": self.compiled, "cached": self.cached,
                "compile_time": self.compile_time, "load_time": self.load_time,
                "failures": list(self.failures), "cache_dir": str(cache_dir())}


#: counters of this process (reported by ``ljump bench``).
STATS = CodegenStats()


def function_key(fn: Any, cc: str) -> str:
    """SHA-256 of what determines the compiled code: the Function, compiler and CasADi."""
    import casadi as ca

    digest = hashlib.sha256()
    digest.update(fn.serialize().encode())
    digest.update(" ".join((cc, *CFLAGS)).encode())
    digest.update(ca.__version__.encode())
    return digest.hexdigest()[:32]


def compiled(fn: Any) -> Any:
    """``fn`` as a compiled external Function (same name, inputs and outputs), from the
    disk cache when possible. Returns ``fn`` itself when no compiler is available or
    compilation fails (the failure is recorded in :data:`STATS`)."""
    import casadi as ca

    cc = compiler()
    if cc is None:
        STATS.failures.append("no C compiler")
        return fn
    key = function_key(fn, cc)
    folder = cache_dir()
    library = folder / f"{fn.name()}_{key}.so"
    start = time.perf_counter()
    if not library.exists():
        try:
            _compile(fn, cc, library)
        except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
            STATS.failures.append(f"{fn.name()}: {type(exc).__name__}: {exc}"[:200])
            return fn
        STATS.compiled += 1
        STATS.compile_time += time.perf_counter() - start
    else:
        STATS.cached += 1
    load_start = time.perf_counter()
    ext = ca.external(fn.name(), str(library))
    STATS.load_time += time.perf_counter() - load_start
    return ext


def _compile(fn: Any, cc: str, library: Path) -> None:
    """Generate C for ``fn`` and build ``library`` atomically."""
    import casadi as ca

    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as tmp:
        source = f"{fn.name()}.c"
        gen = ca.CodeGenerator(source, {"with_header": False})
        gen.add(fn)
        gen.generate(tmp + os.sep)
        partial = Path(tmp) / library.name
        subprocess.run([cc, *CFLAGS, str(Path(tmp) / source), "-o", str(partial), "-lm"],
                       check=True, capture_output=True)
        os.replace(partial, library)  # atomic: other processes see all or nothing
