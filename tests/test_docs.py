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


# a --set suggestion in a config's comment: --set KEY=VALUE, the pair quoted ('...' or "...") or bare (a bare one
# loses the sentence's punctuation after it); suggestions side by side (--set a=1 --set b=2) make one command
_SET = r"""--set\s+(?:'[^']*'|"[^"]*"|\S+)"""
SET_RUN = re.compile(rf"{_SET}(?:\s+{_SET})*")
SET_ONE = re.compile(r"""--set\s+(?:'([^']*)'|"([^"]*)"|(\S+))""")
_PUNCT = ".,;:)`'\""
COMMAND = re.compile(r"\bmpsflood\s+([a-z]+)\b((?:\s+(?:configs/\S+?\.toml|--only\s+[a-z_]+))*)")


def config_comments():
    """(config name, the text of its comments joined into one line) of every shipped config."""
    out = []
    for path in sorted((ROOT / "configs").glob("*.toml")):
        lines = [ln.strip() for ln in path.read_text().splitlines()]
        out.append((path.name, " ".join(ln.lstrip("#").strip() for ln in lines if ln.startswith("#"))))
    return out


def _override(m: re.Match) -> str:
    single, double, bare = m.groups()
    return bare.rstrip(_PUNCT) if bare is not None else single if single is not None else double


SUGGESTED = [(name, [_override(m) for m in SET_ONE.finditer(run.group(0))])
             for name, text in config_comments() for run in SET_RUN.finditer(text)]
COMMANDS = [(name, m.group(1), m.group(2).split()) for name, text in config_comments()
            for m in COMMAND.finditer(text)]


def test_config_comments_suggest_commands():
    """The extraction finds what the shipped configs' comments suggest (an edit that hides one fails here)."""
    assert ("pier_jam_3d.toml", ["scene.timbers=[]"]) in SUGGESTED
    assert ("spheric_test2.toml", ["particles.l0=0.02"]) in SUGGESTED
    assert ("ensemble_sg07.toml", "ensemble", ["configs/ensemble_sg07.toml"]) in COMMANDS


@pytest.mark.parametrize("name, overrides", SUGGESTED, ids=[f"{n}:{' '.join(o)}" for n, o in SUGGESTED])
def test_set_suggested_in_a_config_comment_checks(name, overrides):
    """Each --set a config's comment suggests is accepted: mpsflood check on that config with it exits 0."""
    from click.testing import CliRunner

    from mpsflood.cli import main

    args = ["check", str(ROOT / "configs" / name)] + [a for o in overrides for a in ("--set", o)]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, f"mpsflood {' '.join(args)}: {r.output}"


@pytest.mark.parametrize("name, command, args", COMMANDS, ids=[f"{n}:{c}" for n, c, _ in COMMANDS])
def test_commands_in_config_comments_exist(name, command, args):
    """Each `mpsflood COMMAND ...` in a config's comment names a command that exists, configs that exist and
    pass mpsflood check (an ensemble's also plans), and bench sections (--only NAME) that exist."""
    from click.testing import CliRunner

    from mpsflood.bench import SECTIONS
    from mpsflood.cli import main

    assert command in main.commands, f"{name}: mpsflood {command}"
    for i, a in enumerate(args):
        if a == "--only":
            assert args[i + 1] in SECTIONS, f"{name}: mpsflood bench --only {args[i + 1]}"
        elif a.startswith("configs/"):
            assert (ROOT / a).is_file(), f"{name}: {a}"
            r = CliRunner().invoke(main, ["check", str(ROOT / a)])
            assert r.exit_code == 0, f"{name}: mpsflood check {a}: {r.output}"
            if command == "ensemble":
                from mpsflood.ensemble.spec import plan

                assert plan((ROOT / a).read_text(), [], a, None).members
