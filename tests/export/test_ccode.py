"""C99 export of a discrete controller: compiled with the machine's compiler, fed seeded
random measurements, its commands equal symsusp's own discrete simulation of the same
controller (an independent implementation: numpy's matrix products vs C loops)."""

import json
import subprocess

import control
import numpy as np
import pytest

from symsusp import SymsuspError
from symsusp.export import ccode
from symsusp.sim.linear import simulate

needs_cc = pytest.mark.usefixtures("c_compiler")
N_STEPS = 10_000


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    from symsusp import cli

    folder = tmp_path_factory.mktemp("c") / "full-active"
    assert cli.main(["-q", "export", "c", "full-active", "--dt", "0.0025", "--out",
                     str(folder)]) == 0  # through the command, as a user would
    return folder


@needs_cc
@pytest.mark.slow
def test_c_controller_equals_the_python_discrete_controller(exported, tmp_path, c_compiler):
    CC = c_compiler
    doc = json.loads((exported / "controller.json").read_text())
    sources = [str(exported / "harness.c"), str(exported / "full_active_controller.c")]
    binary = tmp_path / "harness"
    build = subprocess.run([CC, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2",
                            *sources, "-o", str(binary)], capture_output=True, text=True)
    assert build.returncode == 0, build.stderr
    # the model's CasADi C compiles on its own too (dependency-free)
    model_c = subprocess.run([CC, "-std=c99", "-c", str(exported / "full_active_model.c"),
                              "-o", str(tmp_path / "m.o")], capture_output=True, text=True)
    assert model_c.returncode == 0, model_c.stderr
    rng = np.random.default_rng(20261216)
    ny = len(doc["inputs"])
    # measurements of the order of the signals (accelerations m/s^2, travel m, rates rad/s)
    scale = np.array([1.0 if "acc" in n else 1e-2 if "travel" in n else 0.1
                      for n in doc["inputs"]])
    Y = rng.standard_normal((N_STEPS, ny)) * scale
    text = "\n".join(" ".join(f"{float(v)!r}" for v in row) for row in Y) + "\n"
    run = subprocess.run([str(binary)], input=text, capture_output=True, text=True, check=True)
    U_c = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    nu = len(doc["outputs"])
    A = np.array(doc["A"], dtype=float)
    nk = A.shape[0]
    B = np.array(doc["B"], dtype=float).reshape(nk, ny)
    C = np.array(doc["C"], dtype=float).reshape(nu, nk)
    D = np.array(doc["D"], dtype=float).reshape(nu, ny)
    Kd = control.ss(A, B, C, D, doc["dt"],
                    inputs=doc["inputs"], outputs=doc["outputs"])
    U_py = simulate(Kd, Y, doc["dt"])
    U_py = np.column_stack([U_py[n] for n in doc["outputs"]])
    assert U_c.shape == U_py.shape == (N_STEPS, nu)
    # The same double recurrence in two summation orders: each step rounds at ~ n eps
    # (n = 29 terms, eps = 1.1e-16, i.e. ~3e-15 of the terms' size) and the errors pass
    # through the stable A (spectral radius rho < 1), growing at most like 1/(1 - rho).
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    bound = 29 * np.finfo(float).eps / (1.0 - rho)
    assert bound < 1e-12  # the required tolerance is above what rounding can produce
    error = float(np.max(np.abs(U_c - U_py)) / np.max(np.abs(U_py)))
    print(f"C vs Python: {error:.2e} of the output scale; rounding bound {bound:.2e}")
    assert error < 1e-12, (error, bound)
    assert np.max(np.abs(U_py)) > 0  # the controller does answer


def test_unknown_design_is_refused(tmp_path):
    with pytest.raises(SymsuspError, match="unknown design 'nope'; the designs of "):
        ccode.export_controller("nope", tmp_path / "x")


def test_the_module_doctest_runs():
    import doctest

    result = doctest.testmod(ccode, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0


def test_cli_export_c_refuses_a_bad_out_before_any_work(tmp_path, monkeypatch, capsys):
    from symsusp import cli

    monkeypatch.setattr(ccode, "discrete_controller", lambda *a, **k: 1 / 0)
    (tmp_path / "file").write_text("x")
    assert cli.main(["-q", "export", "c", "full-active", "--out", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("symsusp: error: output folder") and "Traceback" not in err
    assert cli.main(["-q", "export", "c", "full-active", "--dt", "0", "--out",
                     str(tmp_path / "c")]) == 2
    assert "0 is not allowed" in capsys.readouterr().err
