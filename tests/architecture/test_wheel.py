"""``pip install .`` (a wheel, not editable) works outside the checkout.

The wheel is built from this tree and installed into a fresh virtual environment whose
dependencies come from this test's environment (a ``.pth`` file adds its site-packages; the
editable hook of the development install is not a site directory there, so only the wheel
provides ``symsusp``).  Then, from an empty folder, ``symsusp reproduce --quick`` runs.
"""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_installed_wheel_reproduces_outside_the_tree(tmp_path):
    wheels = tmp_path / "wheels"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                            "--no-build-isolation", "-q", "-w", str(wheels), str(ROOT)],
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr[-3000:]
    (wheel,) = wheels.glob("symsusp-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True,
                   timeout=300)
    target = next(venv.glob("lib/python*/site-packages"))
    (target / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(venv / "bin/python"),
                              "install", "--no-deps", "-q", str(wheel)],
                             capture_output=True, text=True, timeout=600)
    assert install.returncode == 0, install.stderr[-3000:]
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    where = subprocess.run([str(venv / "bin/python"), "-c",
                            "import symsusp, symsusp.resources as r; print(symsusp.__file__); "
                            "print(r.generated_dir())"],
                           cwd=outside, env=env, capture_output=True, text=True, timeout=300)
    assert where.returncode == 0, where.stderr
    module, generated = where.stdout.split()
    assert module.startswith(str(venv)) and generated.startswith(str(venv))
    run = subprocess.run([str(venv / "bin/symsusp"), "-q", "reproduce", "--quick", "--out",
                          str(outside / "out")], cwd=outside, env=env, capture_output=True,
                         text=True, timeout=3000)
    assert run.returncode == 0, run.stderr[-3000:]
    results = json.loads((outside / "out" / "results.json").read_text())
    assert results["provenance"]["quick"] is True
    assert set(results["designs"]) == {"slow-active", "full-active"}
    # nothing was written next to the run or into the source tree
    assert sorted(p.name for p in outside.iterdir()) == ["out"]
