"""The Python examples of README.md and python/README.md run as written (their first ```python
block each), so that what a newcomer pastes works."""

import pathlib
import re

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def shared_cache(tmp_path_factory):
    """One cache for both examples (they ask for the same tables)."""
    return tmp_path_factory.mktemp("cache")


@pytest.mark.parametrize("readme", ["README.md", "python/README.md"])
def test_the_readme_example_runs(readme, monkeypatch, shared_cache):
    text = (REPO / readme).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, f"{readme} has a Python example"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 5, "the example is five lines"
    monkeypatch.setenv("GLORY_CACHE_DIR", str(shared_cache))
    scope = {}
    exec(compile(code, readme, "exec"), scope)
    assert scope["r"].s1.shape == (3, 3)
    assert scope["t"].p11.shape == (7, 101)
    assert scope["pic"].srgb.shape == (120, 160, 3) and np.all(np.isfinite(scope["pic"].linear))
