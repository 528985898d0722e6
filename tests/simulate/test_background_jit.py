"""Compilation to C in the background (`bondsim.simulate.jit`): runs never wait for the
compiler, the compiled integrator gives the virtual machine's numbers bitwise, a missing or
failing compiler leaves the runs on the virtual machine with the reason, sweeps never
compile, and nothing is left behind at exit (no compiler process, no file)."""

import os
import pickle
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import sympy as sp

import bondsim as bs
import bondsim.config as config
from bondsim.signals import sine
from bondsim.simulate import casadi_route
from bondsim.simulate.casadi_route import without_compilation
from bondsim.simulate.jit import _PENDING, wait_for_compilations, without_duplicates

pytest.importorskip("casadi")

x, v, k, b, F = sp.symbols("x v k b F")
RUN = {"x0": {"x": 1.0}, "inputs": {"F": sine(2.0)}}


@pytest.fixture(autouse=True)
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setattr(config, "JIT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(config, "JIT_FROM", 1)
    monkeypatch.chdir(tmp_path)  # CasADi's copy of the source must not stay here
    yield
    assert wait_for_compilations(timeout=60.0)


def duffing(stiffness=4.0):
    """m = 1: x'' = -k x - x^3 - b x' + F (a fresh System: a model of its own)."""
    return bs.System([x, v], [v, -k * x - x**3 - b * v + F], inputs=[F],
                     params={k: stiffness, b: 0.5})


def gated_compiler(tmp_path):
    """A compiler that waits for a file to appear, then runs the real one."""
    gate = tmp_path / "gate"
    script = tmp_path / "slow-cc"
    script.write_text(f'#!/bin/sh\nwhile [ ! -e "{gate}" ]; do sleep 0.02; done\n'
                      f'exec {casadi_route._compiler()} "$@"\n')
    script.chmod(0o700)
    return str(script), gate


def group_is_gone(group, within=5.0):
    """Whether no process is left in the compiler's process group (its killed members may
    stay zombies for a moment, until their new parent reaps them)."""
    end = time.monotonic() + within
    while time.monotonic() < end:
        try:
            os.killpg(group, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.02)
    return False


NEEDS_GCC = "the background compilation needs a C compiler: .ci/run installs gcc"


def test_runs_do_not_wait_for_the_compiler(tmp_path, monkeypatch):
    assert casadi_route._compiler() is not None, NEEDS_GCC
    script, gate = gated_compiler(tmp_path)
    monkeypatch.setattr(casadi_route, "_compiler", lambda: script)
    system = duffing()
    runs = [system.simulate(10, **RUN) for _ in range(4)]  # the compiler is held back
    assert "compiled to C in the background when run again" in runs[0].stats["reason"]
    for res in runs[1:]:
        assert "being compiled to C in the background" in res.stats["reason"]
    assert not wait_for_compilations(timeout=0.05)  # still held back: pending
    gate.touch()
    assert wait_for_compilations(timeout=60.0)
    compiled = system.simulate(10, **RUN)
    assert f"compiled to C with {script} in the background" in compiled.stats["reason"]
    for res in runs[1:] + [compiled]:
        np.testing.assert_array_equal(runs[0].x, res.x)  # bitwise
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".c")]
    entries = os.listdir(config.JIT_CACHE)
    assert len(entries) == 1 and entries[0].startswith("casadi-") and entries[0].endswith(".so")
    again = pickle.loads(pickle.dumps(system)).simulate(10, **RUN)  # as a new process would
    assert "loaded from the disk cache" in again.stats["reason"]
    np.testing.assert_array_equal(runs[0].x, again.x)


def test_without_a_compiler_the_runs_stay_on_the_virtual_machine(monkeypatch):
    monkeypatch.setattr(casadi_route, "_compiler", lambda: None)
    system = duffing()
    runs = [system.simulate(5, **RUN) for _ in range(3)]
    for res in runs:
        assert res.stats["route"] == "casadi" and "no C compiler found" in res.stats["reason"]
    assert not _PENDING


def test_a_failing_compiler_is_reported_and_not_tried_again(tmp_path, monkeypatch):
    script = tmp_path / "broken-cc"
    script.write_text("#!/bin/sh\necho 'fatal error: out of disk space' >&2\nexit 1\n")
    script.chmod(0o700)
    monkeypatch.setattr(casadi_route, "_compiler", lambda: str(script))
    system = duffing()
    first = system.simulate(5, **RUN)
    system.simulate(5, **RUN)  # starts the compiler
    assert wait_for_compilations(timeout=30.0)
    for _ in range(2):
        res = system.simulate(5, **RUN)
        assert "the C compiler failed: fatal error: out of disk space" in res.stats["reason"]
        assert not _PENDING  # not started again
        np.testing.assert_array_equal(first.x, res.x)


def test_a_compiler_that_cannot_start_is_reported(monkeypatch):
    monkeypatch.setattr(casadi_route, "_compiler", lambda: "/nonexistent/cc")
    system = duffing()
    system.simulate(5, **RUN)
    res = system.simulate(5, **RUN)
    assert "the C compiler could not start" in res.stats["reason"]
    assert "the C compiler could not start" in system.simulate(5, **RUN).stats["reason"]


def test_runs_without_compilation_never_start_the_compiler():
    system = duffing()
    with without_compilation():  # as a sweep's runs
        for _ in range(3):
            res = system.simulate(5, **RUN)
            assert res.stats["reason"].endswith("CasADi's virtual machine")
    assert not _PENDING
    sweep = bs.sweep(duffing(3.0), {"k": [3.0, 3.0, 3.0]}, 5.0, {"x": "final(x)"},
                     processes=1, progress=False, **RUN)
    assert list(sweep["error"]) == [""] * 3 and len(set(sweep["x"])) == 1
    assert not _PENDING


def test_nothing_is_left_behind_at_exit(tmp_path):
    """A process that exits while its compiler runs stops it and removes its files."""
    assert casadi_route._compiler() is not None, NEEDS_GCC
    script, _ = gated_compiler(tmp_path)  # never opened: the compiler runs until stopped
    program = textwrap.dedent(f"""
        import sympy as sp
        import bondsim as bs, bondsim.config as config
        from bondsim.signals import sine
        from bondsim.simulate import casadi_route, jit
        config.JIT_FROM, config.JIT_CACHE = 1, {str(tmp_path / "cache")!r}
        casadi_route._compiler = lambda: {script!r}
        x, v = sp.symbols("x v")
        system = bs.System([x, v], [v, -x - x**3])
        for _ in range(2):
            system.simulate(5.0, x0={{"x": 1.0}})
        print(jit.work_folder(), jit._PENDING[0]._process.pid)
    """)
    source = os.path.dirname(os.path.dirname(bs.__file__))  # this bondsim, wherever it is
    env = {**os.environ, "PYTHONPATH": source}
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path, env=env)
    assert done.returncode == 0, done.stderr
    folder, pid = done.stdout.split()
    assert not os.path.exists(folder)
    assert group_is_gone(int(pid))  # the compiler was stopped, and what it started
    assert sorted(os.listdir(tmp_path)) == ["slow-cc"]  # no source, no cache entry


def test_the_source_holds_the_dae_once():
    """An integrator's C holds its DAE as the oracle and as the right-hand side: the second
    copy becomes a call of the first, and nothing else of the source changes."""
    import casadi as ca

    t, y = ca.SX.sym("t"), ca.SX.sym("y", 2)
    dae = ca.Function("bondsim_dae", [t, y, ca.SX.sym("z", 0), ca.SX.sym("p", 0),
                                      ca.SX.sym("u", 0)],
                      [ca.vertcat(y[1], -ca.sin(y[0]) + ca.cos(t)), ca.SX(0, 1),
                       ca.SX(0, 1), ca.SX(0, 1)], ca.dyn_in(), ca.dyn_out())
    integrator = ca.integrator("bondsim", "cvodes", dae, 0.0, [1.0, 2.0])
    generator = ca.CodeGenerator("bondsim_test")
    for name in integrator.get_function():
        generator.add(integrator.get_function(name))
    source = generator.dump()
    merged = without_duplicates(source)
    assert len(merged) < len(source)
    assert merged.count("return casadi_f0(arg, res, iw, w, mem);") == \
        source.count("return casadi_f0(arg, res, iw, w, mem);") + 1
    kept = [line for line in merged.splitlines() if line.startswith("CASADI_SYMBOL_EXPORT")]
    assert kept == [line for line in source.splitlines()
                    if line.startswith("CASADI_SYMBOL_EXPORT")]


def test_a_forked_child_leaves_its_parents_compiler_alone(tmp_path, monkeypatch):
    assert casadi_route._compiler() is not None, NEEDS_GCC
    script, gate = gated_compiler(tmp_path)
    monkeypatch.setattr(casadi_route, "_compiler", lambda: script)
    system = duffing()
    system.simulate(5, **RUN)
    system.simulate(5, **RUN)  # the compiler starts, held back by the gate
    pid = os.fork()
    if pid == 0:  # the child: the compilation is not its own
        os._exit(0 if wait_for_compilations(timeout=0.0) and not _PENDING else 1)
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert len(_PENDING) == 1 and _PENDING[0].poll() is None  # still running, the parent's
    gate.touch()
    assert wait_for_compilations(timeout=60.0)
    assert "compiled to C with" in system.simulate(5, **RUN).stats["reason"]


def test_the_disk_cache_is_written_whole_and_pruned_oldest_first(tmp_path, monkeypatch):
    folder = tmp_path / "pruned"
    folder.mkdir()
    for age, name in enumerate(["casadi-old.so", "casadi-older.bin"]):
        entry = folder / name
        entry.write_bytes(b"x" * 600_000)
        os.utime(entry, (1e9 - age, 1e9 - age))
    library = tmp_path / "new.so"
    library.write_bytes(b"y" * 600_000)
    monkeypatch.setattr(config, "JIT_CACHE_MB", 1.2)  # room for two entries of 0.6 MB
    casadi_route._store(str(folder), str(folder / "casadi-new.so"), str(library))
    assert sorted(os.listdir(folder)) == ["casadi-new.so", "casadi-old.so"]
    assert (folder / "casadi-new.so").read_bytes() == library.read_bytes()
    casadi_route._store(str(folder), str(folder / "casadi-gone.so"), str(tmp_path / "none"))
    assert sorted(os.listdir(folder)) == ["casadi-new.so", "casadi-old.so"]  # no .tmp left


def test_a_model_with_algebraic_variables_is_compiled_for_idas():
    z = sp.Symbol("z")
    system = bs.System([x], [-z + F], algebraic=[z], residuals=[z**3 + z - k * x],
                       inputs=[F], params={k: 2.0})
    run = {"x0": {"x": 1.0}, "z0": {"z": 0.8}, "inputs": {"F": sine(0.5)}}
    first = system.simulate(5, **run)
    system.simulate(5, **run)
    assert wait_for_compilations(timeout=60.0)
    compiled = system.simulate(5, **run)
    assert compiled.stats["route"] == "casadi" and compiled.stats["method"] == "IDA"
    assert "compiled to C with" in compiled.stats["reason"], compiled.stats["reason"]
    np.testing.assert_array_equal(first.x, compiled.x)
    np.testing.assert_array_equal(first["z"], compiled["z"])
