"""The Python examples in the README and docs/ run (each file's blocks in order, one
namespace, as a reader would paste them)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"```python\n(.*?)```", re.S)


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_python_blocks_run(page, tmp_path, monkeypatch):
    blocks = BLOCK.findall(page.read_text(encoding="utf-8"))
    (tmp_path / "examples").symlink_to(ROOT / "examples")  # pages refer to examples/
    monkeypatch.chdir(tmp_path)  # and may write files
    namespace: dict = {"__name__": "__docs__"}
    for k, block in enumerate(blocks, start=1):
        try:
            exec(compile(block, f"{page.name}, python block {k}", "exec"), namespace)
        except Exception as error:  # noqa: BLE001 - reported with the page and the block
            raise AssertionError(f"{page.name}, python block {k} fails: {error!r}") from error
