"""What the tests of the glory package share: the repository's programs (the ``glory`` CLI and
``glory-server``, built by cargo) and the shared reference data.

A program or folder that is missing skips the tests that need it, with one line; under
``GLORY_REQUIRE_ALL=1`` (set by scripts/test.sh) it fails them instead, as the Rust tests do
through glory-testkit.
"""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def missing(what: str, hint: str):
    if os.environ.get("GLORY_REQUIRE_ALL") == "1":
        pytest.fail(f"{what} is missing and GLORY_REQUIRE_ALL=1: {hint}")
    pytest.skip(f"{what} is missing: {hint}")


def program(name: str) -> str:
    """``$GLORY_BIN_DIR/name``, else the cargo target dir's debug build of it, else PATH."""
    dirs = [os.environ.get("GLORY_BIN_DIR")]
    target = os.environ.get("CARGO_TARGET_DIR") or str(REPO / "target")
    dirs += [os.path.join(target, "debug"), os.path.join(target, "release")]
    for d in dirs:
        if d and os.access(os.path.join(d, name), os.X_OK):
            return os.path.join(d, name)
    found = shutil.which(name)
    if found:
        return found
    missing(name, "build it with `cargo build -p glory-cli -p glory-server`, or set GLORY_BIN_DIR")


@pytest.fixture(scope="session")
def glory_cli() -> str:
    return program("glory")


@pytest.fixture(scope="session")
def glory_server_bin() -> str:
    return program("glory-server")


@pytest.fixture(scope="session")
def shared() -> pathlib.Path:
    d = os.environ.get("GLORY_SHARED")
    path = pathlib.Path(d) if d else REPO.parent / "shared"
    if not (path / "reference").is_dir():
        missing("the shared reference data", "CI lays shared/ beside the repository; elsewhere set GLORY_SHARED")
    return path


@pytest.fixture
def cache_dir(tmp_path):
    """A fresh table cache per test, so that a test neither reads nor fills another's."""
    d = tmp_path / "cache"
    d.mkdir()
    return d
