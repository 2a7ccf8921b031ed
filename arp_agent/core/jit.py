"""Compiled or not: one process-wide choice, made when this module is first imported.

With numba installed, :func:`jit` compiles the core's functions and caches their machine code
in ``__pycache__``; without numba, or with ``ARP_FLEET_PURE_PYTHON=1``, it hands them back and
the same source runs as Python. Cached code is stamped with a digest of every source a
function may call (numba checks only its own file), so any change compiles it again.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

PURE_PYTHON = "ARP_FLEET_PURE_PYTHON"
"""Set to anything but ``""`` or ``0``, this environment variable keeps numba out."""

COMPILED = os.environ.get(PURE_PYTHON, "") in ("", "0") and (
    importlib.util.find_spec("numba") is not None
)
"""Whether the core runs compiled in this process (numba installed, loading, not kept out)."""

if COMPILED:
    try:
        import numba
        from numba.core import caching
    except Exception as error:  # numba found but failing (too old for the numpy installed, say)
        COMPILED = False
        warnings.warn(
            f"numba did not load ({type(error).__name__}: {error}): the core runs as Python, "
            f"the same results, slower ({PURE_PYTHON}=1 says so without trying).",
            RuntimeWarning,
            stacklevel=2,
        )

_F = TypeVar("_F", bound=Callable[..., Any])

_SOURCES: dict[Path, tuple[Path, ...]] = {}
"""Each folder of jitted modules, and the folders whose functions it calls (itself too)."""


def register_sources(folder: Path, *calls: Path) -> None:
    """Declare ``folder`` as holding jitted modules that call those of ``calls`` (before any
    of its functions is compiled): a change to any of them recompiles its functions."""
    _SOURCES[folder.resolve()] = (folder.resolve(), *(c.resolve() for c in calls))


@functools.cache
def _digest(folder: Path) -> str:
    sha = hashlib.sha256()
    for root in _SOURCES[folder]:
        for path in sorted(root.glob("*.py")):
            sha.update(path.name.encode() + b"\0" + path.read_bytes())
    return sha.hexdigest()


register_sources(Path(__file__).parent)

if COMPILED:
    _InTree = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
    _Impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl

    class _CoreLocator(_InTree):  # type: ignore[misc, valid-type]
        """numba's in-tree cache, stamped with the digest of the sources a function may call."""

        def get_source_stamp(self) -> str:
            return _digest(Path(self._py_file).resolve().parent)

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if Path(py_file).resolve().parent not in _SOURCES:
                return None
            return super().from_function(py_func, py_file)

    _Impl._locator_classes = [_CoreLocator, *_Impl._locator_classes]

    class _FirstCompile(numba.core.event.Listener):
        """Says once on stderr that numba is compiling the core: the first start takes about
        half a minute, and a command would otherwise sit silent through it."""

        said = False

        def on_start(self, event: Any) -> None:
            function = event.data["dispatcher"].py_func
            folder = Path(function.__code__.co_filename).resolve().parent
            if not self.said and folder in _SOURCES:
                type(self).said = True
                sys.stderr.write(
                    "arp-fleet: numba is compiling the simulator's core, once (under a minute; "
                    f"later runs load it from __pycache__; {PURE_PYTHON}=1 runs it as Python)\n"
                )

        def on_end(self, event: Any) -> None:
            pass

    numba.core.event.register("numba:compile", _FirstCompile())

    def jit(function: _F) -> _F:
        """``function`` compiled by numba, its machine code cached on disk."""
        return numba.njit(cache=True)(function)  # type: ignore[return-value]

else:

    def jit(function: _F) -> _F:
        """``function`` itself: the core runs as Python in this process."""
        return function
