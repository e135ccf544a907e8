"""Shared set-up of the Python package's tests: the CLI binary to compare with."""

import importlib.util
import os
import pathlib
import shutil
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_binary():
    """The `vfrcas` binary to compare the package with: $VFRCAS_BIN, or the workspace's build
    (`cargo test --workspace` builds target/debug/vfrcas), or one on the PATH."""
    env = os.environ.get("VFRCAS_BIN")
    if env:
        return env
    for p in (ROOT / "target" / "debug" / "vfrcas", ROOT / "target" / "release" / "vfrcas"):
        if p.exists():
            return str(p)
    return shutil.which("vfrcas")


@pytest.fixture(scope="session")
def vfrcas_bin():
    b = cli_binary()
    if b is None:
        if os.environ.get("VFRCAS_REQUIRE_CLIENTS"):
            pytest.fail("no vfrcas binary to compare with (build it with cargo build)")
        pytest.skip("no vfrcas binary to compare with")
    return b


def load_harness(name, needs, package):
    """The harness `python/harness/NAME.py` as a module, once the module `needs` (from the pip
    package `package`) is importable: the test skips without it, or fails when
    VFRCAS_REQUIRE_CLIENTS is set."""
    if importlib.util.find_spec(needs) is None:
        if os.environ.get("VFRCAS_REQUIRE_CLIENTS"):
            pytest.fail(f"{package} is not installed")
        pytest.skip(f"{package} is not installed")
    spec = importlib.util.spec_from_file_location(name, ROOT / "python" / "harness" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def harness_loader():
    return load_harness
