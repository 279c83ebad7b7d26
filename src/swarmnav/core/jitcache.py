"""numba's on-disk cache, keyed on a digest of the whole package's source.

numba keys a cached function on its own file: it does not notice that a record
(:mod:`swarmnav.core.records`) or a callee in another file has changed, and would load machine code
compiled for the old layout. So every swarmnav function is cached under a stamp that is the
digest of all of swarmnav's ``.py`` files (:func:`package_digest`): any edit anywhere recompiles
everything once, and nothing stale is ever loaded. Where the cache lives is numba's usual choice
(``NUMBA_CACHE_DIR``, else the ``__pycache__`` beside the source, else the user's cache).

:func:`install` runs when :mod:`swarmnav` is imported, before any kernel is defined. It uses
numba's cache-locator hook (``numba.core.caching.CacheImpl._locator_classes``); should a numba
release drop that hook, swarmnav warns and falls back to numba's own stamps, and then the cache
must be cleared by hand after editing kernels (README, Development).
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import tempfile
import warnings
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]  # swarmnav/: its sources key the cache


@functools.cache
def package_digest() -> str:
    """SHA-256 of every ``.py`` file of the package (names and contents), in a fixed order."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(path.relative_to(PACKAGE).as_posix().encode() + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


# --- stamps: which compiled code the cache holds (for swarmnav.cli.tiers) -------------------------


def jit_enabled() -> bool:
    """Whether numba compiles in this process (not ``NUMBA_DISABLE_JIT``)."""
    import numba

    return not numba.config.DISABLE_JIT


@functools.cache
def _source_digest() -> str:
    """What compiled code depends on: swarmnav's sources and the numba and Python versions."""
    import numba

    return hashlib.sha1(f"{numba.__version__} {sys.version} {package_digest()}".encode()).hexdigest()[:16]


def _cache_dir() -> Path:
    """Where numba caches the engine's compiled loop (so that clearing its cache clears the stamps)."""
    from swarmnav.core.stepping import advance

    cache = getattr(advance, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    return Path(path) if path else Path(tempfile.gettempdir())


def stamp_path(controller: str, drones: int) -> Path:
    """The stamp that says the compiled code of ``controller`` for a swarm of ``drones`` (which
    decides between the one-thread and the all-threads loops) is in numba's cache."""
    from swarmnav.controllers.registry import BUILTINS, controller_class
    from swarmnav.core.jit import drone_split
    from swarmnav.core.records import Parallel

    kind = "parallel" if isinstance(drone_split(drones), Parallel) else "serial"
    # controllers that share their compiled code (coaware-literal, coaware's) share a stamp
    family = controller_class(controller).ParamsTuple.__name__ if controller in BUILTINS else controller
    return _cache_dir() / f"swarmnav-compiled-{family}-{kind}-{_source_digest()}"


def is_compiled(controller: str, drones: int) -> bool:
    """Whether :func:`note_compiled` was called for this controller, swarm size and source."""
    return stamp_path(controller, drones).exists()


def note_compiled(controller: str, drones: int) -> None:
    """Leave the stamp of :func:`is_compiled` (called by the engine once its code is loaded)."""
    if not jit_enabled():
        return
    path = stamp_path(controller, drones)
    if not path.exists():
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.touch()
        except OSError:
            pass  # a read-only cache only costs the next first run its interpreted head start


def will_compile(controller: str, drones: int) -> bool:
    """Whether a compiled run of this built-in controller and swarm size compiles first (no stamp)."""
    from swarmnav.controllers.registry import BUILTINS

    return jit_enabled() and controller in BUILTINS and not is_compiled(controller, drones)


# how cache files carry the package digest in their names
_DIGEST_MARK = "src"
DIGEST_CHARS = 12
_pruned: set[str] = set()


def _prune_once(folder: str) -> None:
    """Remove from ``folder`` (one of swarmnav's own: only its functions are cached there) the cache
    files of other versions of its sources, once a process: each edit or upgrade leaves a full set
    behind, 30 MB of them."""
    if folder in _pruned:
        return
    _pruned.add(folder)
    current = f"-{_DIGEST_MARK}{package_digest()[:DIGEST_CHARS]}."
    try:
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        if name.endswith((".nbi", ".nbc")) and current not in name:
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                pass  # another process's, or read-only: it only costs disk


def _in_package(py_file: str) -> bool:
    try:
        Path(py_file).resolve().relative_to(PACKAGE)
    except (ValueError, OSError):
        return False
    return True


def install() -> None:
    """Put :class:`PackageStampLocator` first among numba's cache locators (once)."""
    try:
        from numba.core import caching

        locators = caching.CacheImpl._locator_classes
        fallbacks = (caching.UserProvidedCacheLocator, caching.InTreeCacheLocator, caching.UserWideCacheLocator)
    except (ImportError, AttributeError):  # pragma: no cover - a numba without the hook
        warnings.warn(
            "swarmnav: numba's cache-locator hook is missing; clear __pycache__ after editing kernels", stacklevel=2
        )
        return
    if any(getattr(cls, "swarmnav", False) for cls in locators):
        return

    class PackageStampLocator(caching._CacheLocator):
        """numba's usual locator for a swarmnav file, with the package's digest as its stamp."""

        swarmnav = True

        def __init__(self, inner) -> None:
            self._inner = inner

        def __getattr__(self, name: str):
            return getattr(self._inner, name)  # what else numba reads of a locator (its file, line)

        def ensure_cache_path(self) -> None:
            self._inner.ensure_cache_path()
            _prune_once(self._inner.get_cache_path())

        def get_cache_path(self) -> str:
            return self._inner.get_cache_path()

        def get_source_stamp(self) -> str:
            return package_digest()

        def get_disambiguator(self) -> str:
            # the digest in the file's name too: numba unpickles an index before it compares the
            # stamp, and an index of other sources can name a record that no longer exists there
            # (a crash, not a miss, for whoever upgrades swarmnav over an in-tree cache)
            return f"{self._inner.get_disambiguator()}-{_DIGEST_MARK}{package_digest()[:DIGEST_CHARS]}"

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _in_package(py_file):
                return None
            for fallback in fallbacks:
                inner = fallback.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
            return None

    locators.insert(0, PackageStampLocator)
