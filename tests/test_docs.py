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


LINK = re.compile(r"\]\(([^)#:]+\.md)\)")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_links_between_pages_resolve(page):
    missing = [target for target in LINK.findall(page.read_text(encoding="utf-8"))
               if not (page.parent / target).is_file()]
    assert not missing, f"{page.name} links to missing pages: {missing}"


def test_nothing_refers_to_a_document_outside_the_repository():
    """Users have the repository only: the design lives in docs/architecture.md."""
    texts = [*PAGES, *sorted((ROOT / "src").rglob("*.py"))]
    stale = [str(path.relative_to(ROOT)) for path in texts
             if re.search(r"shared/|DESIGN\.md", path.read_text(encoding="utf-8"))]
    assert not stale, f"refer to docs/architecture.md instead: {stale}"


def test_architecture_page_describes_every_error_class():
    from bondsim.core import errors

    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    missing = [name for name in errors.__all__ if not re.search(rf"\b{name}\b", text)]
    assert not missing, f"docs/architecture.md does not describe {missing}"
    for part in ("System.replace", "WeakKeyDictionary", "SolverOptions", "bondsim.config",
                 "core/expressions.py", "tests/test_architecture.py", "Pantelides"):
        assert part in text.replace("system.replace", "System.replace"), part


def test_security_page_gives_the_limits_bondsim_config_has():
    """Each row of the limits table names a constant of bondsim.config and its default."""
    import bondsim.config as config

    text = (ROOT / "docs" / "security.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| [^|]+ \| `([A-Z_]+)`[^|]*\| ([\d,]+)", text, re.M)
    assert len(rows) >= 7, rows
    for name, default in rows:
        assert hasattr(config, name), f"docs/security.md names bondsim.config.{name}"
        assert getattr(config, name) == int(default.replace(",", "")), name
    for name in re.findall(r"`(?:bondsim\.config\.)?([A-Z][A-Z_]{3,})`", text):
        assert hasattr(config, name), f"docs/security.md names bondsim.config.{name}"
