"""Shared fixtures for the end-to-end tests of dem2d.

The binary is ``$DEM2D`` if set, else ``<repo>/build/dem2d``. ``make test``
runs the hostile-input tests a second time on the sanitizer build
(``DEM2D=build-asan/dem2d DEM2D_SANITIZED=1``); tests that cannot run under
AddressSanitizer (an address-space limit, timings) skip themselves there
with ``@needs_plain_build``. A missing binary
fails the tests that need it (it never skips them): build it first with
``meson setup build && meson compile -C build``.
"""
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


SANITIZED = bool(os.environ.get("DEM2D_SANITIZED"))

#: for tests that cannot run under AddressSanitizer (RLIMIT_AS: ASan maps
#: terabytes of shadow memory), run on the plain build only
needs_plain_build = pytest.mark.skipif(SANITIZED, reason="RLIMIT_AS and ASan do not mix")


def dem2d_path():
    """Path of the dem2d binary under test (not checked for existence)."""
    return Path(os.environ.get("DEM2D") or REPO / "build" / "dem2d").resolve()


@pytest.fixture(scope="session")
def dem2d():
    """Path of the dem2d binary; fails the test if it is missing."""
    path = dem2d_path()
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"dem2d binary not found at {path}: build it with "
                    "`meson setup build && meson compile -C build` "
                    "or set DEM2D", pytrace=False)
    return path


@pytest.fixture
def run_dem2d(dem2d):
    """A function ``run_dem2d(args, cwd, timeout=600)`` that runs dem2d.

    ``args`` are the command-line arguments after the binary (str or Path);
    returns the ``subprocess.CompletedProcess`` with text stdout and stderr.
    """
    def run(args, cwd, timeout=600):
        return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd,
                              capture_output=True, text=True, timeout=timeout)
    return run


#: the pair kernels' instruction sets (DEM2D_SIMD), lowest first
KERNEL_SETS = ("portable", "avx2", "avx512")


def kernels_runnable(name):
    """None when this build and processor run the kernel set ``name``, else
    why not (dem2d's own message: not in this build, or not on this
    processor). Any other failure of the check is an error, not a skip."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run([str(dem2d_path()), str(REPO / "configs" / "melt.ini"), "--check",
                               "-o", str(Path(tmp) / "out")],
                              capture_output=True, text=True, timeout=60,
                              env=dict(os.environ, DEM2D_SIMD=name))
    if proc.returncode == 0:
        return None
    first = proc.stderr.strip().splitlines()[0] if proc.stderr.strip() else ""
    if first.startswith("environment: DEM2D_SIMD: "):
        return first
    raise RuntimeError(f"dem2d --check with DEM2D_SIMD={name} failed:\n{proc.stderr}")


@pytest.fixture(params=KERNEL_SETS)
def kernel_set(request, dem2d, monkeypatch):
    """Each kernel set in turn, forced through DEM2D_SIMD for the dem2d runs
    of the test; skipped, with dem2d's reason, where this build or processor
    lacks it."""
    why = kernels_runnable(request.param)
    if why:
        pytest.skip(f"{request.param} kernels: {why}")
    monkeypatch.setenv("DEM2D_SIMD", request.param)
    return request.param
