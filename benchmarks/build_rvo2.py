"""Build RVO2 at its best for ``benchmarks/run.py``: compiled here from source, with its own OpenMP.

RVO2's ``RVOSimulator::doStep`` runs its agents in an ``#pragma omp parallel for``, but its CMake
option ``ENABLE_OPENMP`` is off by default, and the ``pyrvo`` wheel on PyPI (the ``bench`` extra)
is built without it, and runs slower than the same source built here: on this machine the wheel
ran the 10,000-drone fleet at 380,000 agent-steps/s, the same source compiled here at 543,000 on
one thread and 959,000-1,028,000 with OpenMP on both cores (benchmarks/RESULTS.md, 2026-12-23).
Comparing swarmnav's threads with the wheel's one thread flattered swarmnav.

This script downloads the source distribution of the installed pyrvo (RVO2 2.0.3 with its
binding), builds a wheel of it with ``-C cmake.define.ENABLE_OPENMP=ON`` and installs that into
``benchmarks/.rvo2-openmp`` (not into the environment: the wheel's pyrvo stays what the tests
compare ``orca`` with). ``run.py`` then times RVO2 three ways: the wheel, this build on one
thread (``OMP_NUM_THREADS=1``) and this build on every core. It needs a C++ compiler with OpenMP
(gcc's libgomp) and the package index; scikit-build-core brings CMake and ninja::

    python benchmarks/build_rvo2.py
    python benchmarks/run.py --fleet-only --sizes 10000
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
TARGET = HERE / ".rvo2-openmp"


def pip(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "pip", *args], check=True)


def build(target: Path, version: str) -> Path:
    """Build pyrvo ``version`` from source with OpenMP into ``target``; returns the target."""
    with tempfile.TemporaryDirectory() as work:
        pip("download", f"pyrvo=={version}", "--no-binary", "pyrvo", "--no-deps", "-d", work, "-q")
        sdist = next(Path(work).glob("pyrvo-*.tar.gz"))
        pip("wheel", str(sdist), "--no-deps", "-C", "cmake.define.ENABLE_OPENMP=ON", "-w", work, "-q")
        wheel = next(Path(work).glob("pyrvo-*.whl"))
        if target.exists():
            shutil.rmtree(target)
        pip("install", "--no-deps", "--target", str(target), str(wheel), "-q")
    libraries = list((target / "pyrvo").rglob("libRVO.so*"))
    linked = subprocess.run(["ldd", str(libraries[0])], capture_output=True, text=True).stdout if libraries else ""
    if "gomp" not in linked and "libomp" not in linked:
        raise SystemExit(f"{target}: RVO2 was built without OpenMP (is the compiler's OpenMP installed?)")
    return target


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", type=Path, default=TARGET, help="where to install it (run.py's --rvo2-openmp)")
    try:
        installed = metadata.version("pyrvo")
    except metadata.PackageNotFoundError:
        installed = "0.4.3"
    parser.add_argument("--version", default=installed, help="pyrvo's version (default: the installed one)")
    args = parser.parse_args()
    print(f"RVO2 with OpenMP (pyrvo {args.version}) in {build(args.target, args.version)}")


if __name__ == "__main__":
    main()
