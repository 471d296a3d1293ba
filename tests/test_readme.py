"""Every shell command block of README.md, pasted as a user would.

Each ``gyrofem ...`` line (continuations joined, comments dropped) runs through the CLI in one
scratch folder, in README order (a later command may read what an earlier one wrote), on coarse
copies of the repository's case files (16 × 4 target elements; the embedded reference device of
``gyrofem run`` likewise) and must exit 0. ``python -m MODULE`` / ``python SCRIPT`` lines are
studies and benchmarks that take minutes: the module or script must exist and compile. The
install lines (``pip ...``) and ``python -m pytest`` (this suite) are not run. A README example
that breaks (a renamed option, a wrong continuation, a missing file) fails here.
"""
from __future__ import annotations

import importlib.util
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent
README = ROOT / "README.md"
COMMAND_WORDS = ("gyrofem", "python", "pip")
#: placeholders of the README examples -> what the test substitutes
PLACEHOLDERS = {"CASE.toml": "cases/point_mass.toml", "DIR": "misplaced_out", "case.toml": "cases/point_mass.toml"}


COARSE = {"n_circumferential": 16, "n_axial": 4, "base_radial_elements": 2, "disk_axial_elements": 2,
          "stem_axial_elements": 1, "stem_radial_elements": 1, "corner_radial_elements": 0}


def coarse(text: str) -> str:
    """A case file's text with a coarse mesh: 16 × 4 target elements on the wall (the loader's
    minimum around), a 2 × 2 base section (README: 1 % stiff, enough for a smoke test)."""
    for key in COARSE:
        text = re.sub(rf"^\s*{key}\s*=.*$", "", text, flags=re.M)
    lines = "".join(f"{k} = {v}\n" for k, v in COARSE.items())
    if re.search(r"^\s*\[mesh\]", text, re.M):
        return re.sub(r"^(\s*\[mesh\][^\n]*\n)", lambda m: m.group(1) + lines, text, count=1, flags=re.M)
    return text + "\n[mesh]\n" + lines


#: a README command line whose comment says "(long)" is checked, not run: its options are parsed by
#: the subcommand's own parser (minutes of work or a cluster address the tests cannot provide)
LONG = "(long)"


def readme_commands() -> list[list[str]]:
    """Commands of the README's shell blocks (blocks with at least one command line); a command
    from a line marked ``(long)`` ends with the token ``LONG``."""
    out = []
    for block in re.findall(r"^```[a-z]*\n(.*?)^```", README.read_text(encoding="utf-8"), re.M | re.S):
        joined = re.sub(r"\\\n\s*", " ", block)
        lines = [ln for ln in joined.splitlines() if ln.strip()]
        if not any(ln.split()[0] in COMMAND_WORDS for ln in lines):
            continue        # a diagram or a file listing
        for ln in lines:
            tokens = shlex.split(ln, comments=True)
            while tokens:       # `a && b`: two commands
                cut = tokens.index("&&") if "&&" in tokens else len(tokens)
                command, tokens = tokens[:cut], tokens[cut + 1:]
                assert command and command[0] in COMMAND_WORDS, f"README shell block line is not a command: {ln!r}"
                out.append(command + ([LONG] if LONG in ln.split("#", 1)[-1] and "#" in ln else []))
    return out


COMMANDS = readme_commands()


def test_readme_has_the_documented_examples():
    names = [" ".join(c[:2]) for c in COMMANDS]
    for expected in ("gyrofem run", "gyrofem modes", "gyrofem harmonic", "gyrofem reduce", "gyrofem control",
                     "gyrofem feedback", "gyrofem flugge", "gyrofem validate"):
        assert expected in names, expected
    assert any("rate-step" in c for c in COMMANDS), "control --study rate-step is not documented"


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    work = tmp_path_factory.mktemp("readme")
    (work / "cases").mkdir()
    for f in (ROOT / "cases").glob("*.toml"):
        (work / "cases" / f.name).write_text(coarse(f.read_text(encoding="utf-8")), encoding="utf-8")
    cache = tmp_path_factory.mktemp("readme_cache")
    return work, cache


@pytest.mark.slow
@pytest.mark.parametrize("tokens", COMMANDS, ids=[" ".join(c)[:60] for c in COMMANDS])
def test_readme_command(tokens, scratch, monkeypatch, capsys):
    work, cache = scratch
    tokens = [PLACEHOLDERS.get(t, t) for t in tokens]
    if tokens[0] == "pip" or tokens[1:3] == ["-m", "pytest"]:
        pytest.skip("install / test-suite command")
    if tokens[0] == "python":
        if tokens[1] == "-m":
            assert importlib.util.find_spec(tokens[2]) is not None, f"README names a missing module {tokens[2]}"
        else:
            script = ROOT / tokens[1]
            assert script.is_file(), f"README names a missing script {tokens[1]}"
            compile(script.read_text(encoding="utf-8"), str(script), "exec")
        return
    import gyrofem.fem.case as case_module
    from gyrofem.cli.main import main
    if tokens[-1] == LONG:
        import argparse
        import importlib as il
        from gyrofem.cli.main import SUBCOMMANDS
        module = il.import_module(SUBCOMMANDS[tokens[1]][0])
        parser = argparse.ArgumentParser(prog=f"gyrofem {tokens[1]}")
        module.add_arguments(parser)
        parser.parse_args(tokens[2:-1])          # the options exist and parse; the work is not run
        return
    reference = coarse(case_module.embedded_case_text())
    monkeypatch.setattr(case_module, "embedded_case_text", lambda name=case_module.DEFAULT_CASE: reference)
    monkeypatch.chdir(work)
    monkeypatch.setenv("GYROFEM_QUIET", "1")
    monkeypatch.setenv("GYROFEM_CACHE_DIR", str(cache))
    rc = main(tokens[1:])
    err = capsys.readouterr().err
    assert rc == 0, f"`{' '.join(tokens)}` exited {rc}: {err.strip()[-500:]}"
