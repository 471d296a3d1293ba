"""A new user's bad inputs through the CLI (beyond tests/invalid_cases): each one is rejected with
the right exit code and one line on stderr naming the field, option or path, with no traceback,
and leaves nothing written. Those that used to fail only after minutes of work (a mode pair the
wiring cannot reach, a huge mesh) must fail in under 5 s."""
from __future__ import annotations

import json
import math
import os
import shutil
import time
from pathlib import Path

import pytest

from gyrofem.cli.main import main

#: a small shell-only case (1280 DOFs): every check that needs a mesh stays cheap
TINY = """[supports.base]
type = "clamped"
[ceramics]
count = 0
[flats]
layout = "none"
[mesh]
n_circumferential = 16
n_axial = 4
[analysis]
run = ["modes"]
"""

PARAMS = dict(frequency_hz=15000.0, split_hz=1.0, mode_angle_deg=10.0, tau1_s=25.0, tau2_s=25.5,
              damping_angle_deg=0.0, bryan_factor=0.3, n=2)


def _snapshot(root: Path) -> set:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A private current folder; the fixture asserts nothing was written in it by the command."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GYROFEM_QUIET", "1")
    monkeypatch.delenv("GYROFEM_DEBUG", raising=False)
    return tmp_path


def write(path: Path, text, mode="w") -> str:
    if mode == "wb":
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


def check(work: Path, capsys, argv, expect, code=2, max_s=None):
    """Run ``gyrofem argv``; assert exit code, one line naming ``expect``, no traceback, nothing written."""
    before = _snapshot(work)
    t0 = time.perf_counter()
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:       # argparse usage errors
        rc = exc.code
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("[gyrofem] warning")]
    assert rc == code, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for e in (expect if isinstance(expect, (list, tuple)) else [expect]):
        assert e in lines[0], lines[0]
    assert _snapshot(work) == before, "something was written"
    if max_s is not None:
        assert elapsed < max_s, f"took {elapsed:.1f} s"
    return lines[0]


# ------------------------------------------------------------------------------- case files
def test_non_utf8_case_file(work, capsys):
    f = write(work / "latin.toml", '[case]\nname = "\xe9t\xe9"\n'.encode("latin-1"), "wb")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "not UTF-8"])


def test_binary_case_file(work, capsys):
    f = write(work / "bin.toml", b"\x7fELF\x02\x01\x01\x00\x00\x00" * 20, "wb")
    check(work, capsys, ["run", f, "-o", "out"], [f, "not a text file"])


def test_utf8_bom_is_accepted_and_lines_still_count(work, capsys):
    f = write(work / "bom.toml", "\ufeff[ceramics]\nthickness = -1\n".encode("utf-8"), "wb")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "ceramics.thickness", "positive"])


def test_case_file_is_a_folder(work, capsys):
    (work / "d.toml").mkdir()
    check(work, capsys, ["run", "d.toml", "-o", "out"], ["d.toml", "folder"])


def test_case_file_missing(work, capsys):
    check(work, capsys, ["modes", "nope.toml"], ["nope.toml", "cannot read"])


def test_thickness_1e300_overflow(work, capsys):
    f = write(work / "t.toml", "[ceramics]\nthickness = 1e300\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "ceramics.thickness"])


def test_ceramic_wider_than_the_cylinder(work, capsys):
    f = write(work / "t.toml", "[ceramics]\nwidth = 1.0\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "ceramics.width"])


def test_three_ceramics_default_nets_no_pair_fast(work, capsys):
    """Used to run a 138 s generation pass before failing in the reduction."""
    f = write(work / "c3.toml", "[ceramics]\ncount = 3\n[analysis]\nrun = [\"modes\", \"reduce\"]\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "ceramics.count", "primary"], max_s=5.0)


def test_huge_circumferential_count_fast(work, capsys):
    f = write(work / "nc.toml", "[mesh]\nn_circumferential = 100000\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "mesh.n_circumferential", "DOFs", "max_dofs"], max_s=5.0)


def test_480_by_240_mesh_refused_fast(work, capsys):
    f = write(work / "big.toml", "[mesh]\nn_circumferential = 480\nn_axial = 240\n")
    check(work, capsys, ["run", f, "-o", "out"], ["mesh.n_circumferential", "GB"], max_s=5.0)


def test_case_max_dofs_limit(work, capsys):
    f = write(work / "m.toml", TINY + "max_dofs = 500\n")
    check(work, capsys, ["run", f, "-o", "out"], [f, "max_dofs"])


def test_analysis_max_dofs_zero(work, capsys):
    f = write(work / "m.toml", TINY + "max_dofs = 0\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:12", "analysis.max_dofs"])


def test_analysis_n_modes_one(work, capsys):
    f = write(work / "m.toml", TINY + "n_modes = 1\n")
    check(work, capsys, ["run", f, "-o", "out"], ["analysis.n_modes"])


def test_analysis_run_duplicate(work, capsys):
    f = write(work / "m.toml", TINY.replace('run = ["modes"]', 'run = ["modes", "modes"]'))
    check(work, capsys, ["run", f, "-o", "out"], ["analysis.run", "twice"])


def test_empty_output_name_without_o(work, capsys):
    f = write(work / "e.toml", TINY + 'output = ""\n')
    check(work, capsys, ["run", f], [f"{f}:12", "analysis.output", "empty"])


def test_poisson_ratio_override_named_as_written(work, capsys):
    f = write(work / "p.toml", "[materials.steel]\npoisson_ratio = 0.7\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "materials.steel.poisson_ratio", "(-1, 0.5)"])


def test_unknown_override_key_named(work, capsys):
    f = write(work / "p.toml", "[materials.steel]\ndensity = 7800\npoisson = 0.3\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:3", "materials.steel.poisson", "poisson_ratio"])


def test_negative_compliance_override(work, capsys):
    f = write(work / "p.toml", '[materials."PZT-5A"]\ns11E = -1e-12\n')
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "s11E", "positive"])


def test_unphysical_coupling_override(work, capsys):
    f = write(work / "p.toml", '[materials."PZT-5A"]\nd31 = -1e-8\n')
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "d31", "permittivity"])


def test_infinite_youngs_modulus(work, capsys):
    f = write(work / "p.toml", "[materials.steel]\nyoungs_modulus = inf\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "youngs_modulus", "finite"])


def test_overlap_names_pitch_deg(work, capsys):
    f = write(work / "p.toml", "[ceramics]\npitch_deg = 10\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "ceramics.pitch_deg", "overlap"])


def test_nets_without_roles(work, capsys):
    f = write(work / "n.toml", "[nets.a]\nmembers = [1, 5]\n[nets.b]\nmembers = [2, 6]\n"
                               "[analysis]\nrun = [\"reduce\"]\n")
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:1", "nets", "secondary"], max_s=5.0)


def test_nets_on_the_same_pattern(work, capsys):
    # plates 1, 5 (0°, 180°) and 3, 7 (90°, 270°) see the same n = 2 pattern (cos 2θ)
    f = write(work / "n.toml", '[nets.p]\nmembers = [1, 5]\nrole = "primary_sense"\n'
                               '[nets.s]\nmembers = [3, 7]\nrole = "secondary_sense"\n'
                               '[analysis]\nrun = ["reduce"]\n')
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:1", "nets", "same n = 2 pattern"], max_s=5.0)


def test_net_whose_plates_cancel(work, capsys):
    # plates 1 and 3 (0°, 90°): cos 0 + cos 180° = 0 on the n = 2 pattern
    f = write(work / "n.toml", '[nets.p]\nmembers = [1, 3]\nrole = "primary_sense"\n'
                               '[nets.s]\nmembers = [2, 6]\nrole = "secondary_sense"\n'
                               '[analysis]\nrun = ["reduce"]\n')
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:2", "nets.p.members", "cancel"], max_s=5.0)


def test_harmonic_without_ceramics(work, capsys):
    f = write(work / "h.toml", TINY.replace('run = ["modes"]', 'run = ["modes", "harmonic"]'))
    check(work, capsys, ["run", f, "-o", "out"], [f"{f}:4", "ceramics.count", "harmonic"])


# ------------------------------------------------------------------------------ run options
@pytest.mark.parametrize("points", ["0", "-3", "2"])
def test_run_points(work, capsys, points):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["run", f, "--points", points, "-o", "out"], "--points")


def test_run_output_is_an_existing_file(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["run", f, "-o", f], ["-o/--output", "t.toml", "existing file"])


def test_run_output_below_a_file(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["run", f, "-o", "t.toml/sub"], ["-o/--output", "t.toml", "not a folder"])


def test_run_output_not_empty_without_force(work, capsys):
    f = write(work / "t.toml", TINY)
    (work / "old").mkdir()
    (work / "old" / "harmonic.json").write_text("{}")
    check(work, capsys, ["run", f, "-o", "old"], ["old", "not empty", "--force"])


def test_run_max_dofs_option(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["run", f, "-o", "out", "--max-dofs", "100"], ["1,440 DOFs", "--max-dofs"])


def test_run_max_dofs_option_zero(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["run", f, "-o", "out", "--max-dofs", "0"], "--max-dofs")


def test_unknown_option_one_line(work, capsys):
    check(work, capsys, ["run", "--pionts", "3"], ["gyrofem run: error", "--pionts"])


# ---------------------------------------------------------------------------- other commands
def test_modes_vtu_missing_folder(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["modes", f, "--vtu", "no/such/m.vtu"], ["--vtu", "no/such", "does not exist"])


def test_modes_plot_is_a_folder(work, capsys):
    f = write(work / "t.toml", TINY)
    (work / "figs").mkdir()
    check(work, capsys, ["modes", f, "--plot", "figs"], ["--plot", "figs", "folder"])


def test_modes_vtu_and_plot_same_file(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["modes", f, "--vtu", "x.out", "--plot", "x.out"], ["--vtu", "--plot", "x.out"])


@pytest.mark.parametrize("argv, option", [(["--n", "0"], "--n"), (["--n-modes", "1"], "--n-modes"),
                                          (["--target-hz", "-5"], "--target-hz")])
def test_modes_bad_numbers(work, capsys, argv, option):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["modes", f, *argv], option)


def test_modes_no_pair_is_an_error(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["modes", f, "--n", "7", "--vtu", "m.vtu"], ["--n 7", "no n = 7 pair"])


def test_reduce_output_is_a_file(work, capsys):
    write(work / "model.json", "{}")
    check(work, capsys, ["reduce", "-o", "model.json"], ["-o/--output", "model.json", "existing file"])


@pytest.mark.parametrize("argv, option", [(["--residual-modes", "-1"], "--residual-modes"),
                                          (["--modes", "1"], "--modes"), (["--target-hz", "0"], "--target-hz")])
def test_reduce_bad_numbers(work, capsys, argv, option):
    check(work, capsys, ["reduce", *argv, "-o", "out"], option)


def test_reduce_case_without_a_pair_frame(work, capsys):
    f = write(work / "c3.toml", "[ceramics]\ncount = 3\n")
    check(work, capsys, ["reduce", f, "-o", "out"], [f"{f}:2", "ceramics.count"], max_s=5.0)


@pytest.mark.parametrize("argv, option", [(["--points", "2"], "--points"), (["--from", "10"], "--from"),
                                          (["--voltage", "0"], "--voltage"), (["--modes", "0"], "--modes"),
                                          (["--net", "nope"], "'nope'"), (["--plot", "no/dir/a.png"], "--plot")])
def test_harmonic_bad_options(work, capsys, argv, option):
    check(work, capsys, ["harmonic", *argv], option, max_s=5.0)


@pytest.mark.parametrize("argv, option", [(["--sense", "nope"], "--sense"),
                                          (["--displacement-gains", "a,b"], "--displacement-gains"),
                                          (["--displacement-gains=1,2", "--velocity-gains=1,2,3"], "--velocity-gains"),
                                          (["--plot", "no/dir/f.png"], "--plot")])
def test_feedback_bad_options(work, capsys, argv, option):
    check(work, capsys, ["feedback", *argv], option, max_s=5.0)


def test_mesh_output_is_a_file(work, capsys):
    f = write(work / "t.toml", TINY)
    check(work, capsys, ["mesh", f, "-o", f], ["-o/--output", "existing file"])


# ----------------------------------------------------------------------- control model files
def _model_file(work: Path, change) -> str:
    from gyrofem.fem.reduction.export import to_dict
    from gyrofem.fem.reduction.two_mode import ReducedModel
    data = to_dict(ReducedModel.from_generic_gyro(PARAMS))
    change(data)
    path = work / "model.json"
    path.write_text(json.dumps(data))
    return str(path)


def _set_mass(value):
    def change(d):
        d["matrices"]["mass"] = value
    return change


@pytest.mark.parametrize("change, expect", [
    (_set_mass([[math.nan, 0.0], [0.0, 1.0]]), ["mass", "non-finite"]),
    (_set_mass([[-1.0, 0.0], [0.0, 1.0]]), ["mass", "positive definite"]),
    (lambda d: d["matrices"].__setitem__("stiffness", [[1.0, 0.0, 0.0]]), ["stiffness", "shape"]),
    (lambda d: d.pop("matrices"), ["matrices"]),
    (lambda d: d.__setitem__("schema_version", 7), ["schema_version"]),
], ids=["nan-mass", "negative-mass", "stiffness-shape", "no-matrices", "schema-version"])
def test_control_rejects_bad_model_files(work, capsys, change, expect):
    f = _model_file(work, change)
    check(work, capsys, ["control", f], ["model.json", *expect])


def test_control_model_not_json(work, capsys):
    f = write(work / "m.json", "not json")
    check(work, capsys, ["control", f], ["m.json", "JSON"])


def test_control_folder_without_model(work, capsys):
    (work / "res").mkdir()
    check(work, capsys, ["control", "res"], ["reduced_model.json", "not found"])


def test_control_model_and_params(work, capsys):
    f = _model_file(work, lambda d: None)
    check(work, capsys, ["control", f, "--params", "frequency_hz=1"], "not both")


def test_control_negative_amplitude(work, capsys):
    check(work, capsys, ["control", "--params", ",".join(f"{k}={v}" for k, v in PARAMS.items()),
                         "--amplitude", "-1"], "--amplitude")


def test_control_study_into_non_empty_folder(work, capsys):
    (work / "out").mkdir()
    (work / "out" / "old.csv").write_text("x")
    check(work, capsys, ["control", "--params", ",".join(f"{k}={v}" for k, v in PARAMS.items()),
                         "--study", "offset-vs-angle", "-o", "out"], ["out", "not empty"])


def test_control_params_typo(work, capsys):
    check(work, capsys, ["control", "--params", "frequency_hz=15000,splt_hz=1"], ["--params", "splt_hz"])


# ------------------------------------------------------------------------- the error boundary
def test_unexpected_exception_is_one_line_with_bug_report(work, capsys, monkeypatch):
    import gyrofem.cli.modes
    def boom(args):
        raise RuntimeError("synthetic failure")
    monkeypatch.setattr(gyrofem.cli.modes, "run", boom)
    line = check(work, capsys, ["modes"], ["internal error", "RuntimeError: synthetic failure", "bug",
                                          "GYROFEM_DEBUG=1"], code=1)
    assert "issue tracker" in line


def test_debug_env_shows_the_traceback(work, monkeypatch):
    import gyrofem.cli.modes
    def boom(args):
        raise RuntimeError("synthetic failure")
    monkeypatch.setattr(gyrofem.cli.modes, "run", boom)
    monkeypatch.setenv("GYROFEM_DEBUG", "1")
    with pytest.raises(RuntimeError):
        main(["modes"])
    with pytest.raises(RuntimeError):
        main(["--debug", "modes"])


def test_memory_error_is_one_line(work, capsys, monkeypatch):
    import gyrofem.cli.modes
    def boom(args):
        raise MemoryError("Unable to allocate 29.8 GiB")
    monkeypatch.setattr(gyrofem.cli.modes, "run", boom)
    check(work, capsys, ["modes"], ["out of memory", "29.8 GiB", "max_dofs"])


def test_keyboard_interrupt_exit_130(work, capsys, monkeypatch):
    import gyrofem.cli.modes
    def boom(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(gyrofem.cli.modes, "run", boom)
    check(work, capsys, ["modes"], "interrupted", code=130)


def test_permission_error_is_one_line(work, capsys, monkeypatch):
    import gyrofem.cli.modes
    def boom(args):
        raise PermissionError(13, "Permission denied", "/root/locked/summary.json")
    monkeypatch.setattr(gyrofem.cli.modes, "run", boom)
    check(work, capsys, ["modes"], ["/root/locked/summary.json", "Permission denied"])


def test_argparse_prefix_is_not_doubled(work, capsys):
    with pytest.raises(SystemExit):
        main(["--nope"])
    err = capsys.readouterr().err
    assert err.startswith("gyrofem: error:") and "gyrofem gyrofem" not in err


def _default_sigint():
    """preexec_fn: the default SIGINT disposition, as a terminal gives it. A shell without job
    control starts background commands with SIGINT ignored, and Python then leaves it ignored."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_in_a_real_run_ends_by_sigint_and_writes_nothing(tmp_path):
    """SIGINT while the reference device is being assembled: one line, no traceback, no folder, and
    the process ends by SIGINT (what CPython does for any interrupted program; the shell shows
    status 130). Before the entry point re-raised the interrupt, this route ended by SIGINT or
    with 130 depending on whether the signal hit a dataclass being built at a lazy import."""
    import signal
    import subprocess
    import sys
    env = {**os.environ, "GYROFEM_CACHE_DIR": "off"}
    env.pop("GYROFEM_DEBUG", None)
    env.pop("GYROFEM_QUIET", None)
    proc = subprocess.Popen([sys.executable, "-m", "gyrofem.cli.main", "run", "-o", str(tmp_path / "out")], cwd=tmp_path,
                            env=env, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    lines = []
    for line in proc.stderr:            # wait until the work has started (stage log)
        lines.append(line)
        if line.startswith("[gyrofem] assembling"):
            break
    proc.send_signal(signal.SIGINT)
    try:      # KeyboardInterrupt comes at the next bytecode, after the factorization in progress
        rest = proc.communicate(timeout=600)[1]
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("no exit within 600 s of SIGINT:\n" + "".join(lines) + (proc.communicate()[1] or ""))
    err = "".join(lines) + (rest or "")
    assert proc.returncode == -signal.SIGINT, err
    final = [ln for ln in err.strip().splitlines() if ln.strip() and not ln.startswith("[gyrofem]")]
    assert "Traceback" not in err and len(final) == 1 and "interrupted" in final[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


#: a module started with "python -m": gyrofem's own "python -m gyrofem modes", with the command's
#: work replaced by an interrupt raised either plainly or inside code run by exec() of a string
#: (where dataclasses and namedtuple build their methods)
_INTERRUPTED_MODES = """\
import runpy, sys, time
import gyrofem.cli.modes

def run(args):
    {body}

gyrofem.cli.modes.run = run
sys.argv = ["gyrofem", "modes"]
runpy.run_module("gyrofem", run_name="__main__")
"""


@pytest.mark.parametrize("where", ["plain", "inside exec"])
def test_an_interrupt_ends_the_process_by_sigint_wherever_it_is_raised(tmp_path, where):
    """CPython (3.10+, Py_RunMain) ends a "python -m" process by SIGINT when a KeyboardInterrupt
    passed through exec()/eval() of a string, even if the program caught it; the plain one gave
    exit status 130. Both must end the same way: by SIGINT, after one line."""
    import signal
    import subprocess
    import sys
    body = "raise KeyboardInterrupt" if where == "plain" else 'exec("raise KeyboardInterrupt")'
    (tmp_path / "interrupted_modes.py").write_text(_INTERRUPTED_MODES.format(body=body))
    env = {k: v for k, v in os.environ.items() if k not in ("GYROFEM_DEBUG", "GYROFEM_QUIET")}
    proc = subprocess.run([sys.executable, "-m", "interrupted_modes"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120, preexec_fn=_default_sigint)
    assert proc.returncode == -signal.SIGINT, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == ["gyrofem modes: interrupted (Ctrl-C); nothing was written"], proc.stderr


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash (the shell whose loop is tested)")
def test_ctrl_c_stops_a_shell_loop_of_runs(tmp_path):
    """A terminal's Ctrl-C goes to the whole foreground process group: the shell and the running
    command. bash goes on with its loop when the command exits normally (even with status 130)
    and stops only when the command was killed by SIGINT ("wait and cooperative exit";
    M. Cracauer, "Proper handling of SIGINT/SIGQUIT"). The loop here must stop at the first run."""
    import signal
    import subprocess
    import sys
    import time
    (tmp_path / "interrupted_modes.py").write_text(
        _INTERRUPTED_MODES.format(body='open("started", "w").close(); time.sleep(120)'))
    loop = f'for i in 1 2; do "{sys.executable}" -m interrupted_modes; echo "went on after run $i"; done'
    shell = subprocess.Popen(["bash", "-c", loop], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True, preexec_fn=_default_sigint)
    deadline = time.monotonic() + 120
    while not (tmp_path / "started").exists():      # the first run is asleep in its "work"
        assert shell.poll() is None and time.monotonic() < deadline, "".join(shell.communicate())
        time.sleep(0.05)
    os.killpg(shell.pid, signal.SIGINT)     # Ctrl-C: to the shell and its command
    try:
        out, err = shell.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(shell.pid, signal.SIGKILL)
        pytest.fail("the loop went on after Ctrl-C: " + "".join(shell.communicate()))
    assert "went on" not in out and shell.returncode == -signal.SIGINT, (out, err)
    assert "interrupted (Ctrl-C)" in err
