"""The front door and the docs: a short README whose links stay inside the repository, and a docs site that
builds strictly (a broken link, a missing anchor or a page left out of the nav fails)."""

import re
import subprocess
import sys

import pytest

from .helpers import ROOT

LINK = re.compile(r"\]\(([^)\s]+)\)")


def test_readme_is_short_and_links_only_to_files_in_the_repository():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert "make setup-run" in text and "make test" in text  # the commands CI and a newcomer run
    targets = [t for t in LINK.findall(text) if not t.startswith(("http://", "https://", "#"))]
    assert len(targets) >= 8
    for t in targets:
        path = (ROOT / t.split("#")[0]).resolve()
        assert path.is_relative_to(ROOT) and path.exists(), t


def test_docs_build_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "WARNING" not in r.stderr
    assert (tmp_path / "site" / "reference" / "config" / "index.html").exists()
