"""Shared set-up of the Python package's tests: the CLI binary to compare with."""

import os
import pathlib
import shutil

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
