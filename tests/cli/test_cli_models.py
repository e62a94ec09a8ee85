"""``symsusp models`` and ``symsusp show``."""

from __future__ import annotations

import json

import symsusp
from symsusp import cli


def test_models_lists_every_model_with_names(capsys):
    assert cli.main(["models", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == set(symsusp.model_names())
    assert data["slow-active"]["states"] == list(symsusp.model("slow-active").states)


def test_show_entry_by_name(capsys):
    assert cli.main(["show", "slow-active", "--matrix", "A", "--entry", "dz_b,s_f"]) == 0
    out = capsys.readouterr().out
    assert "k_bf/M_b" in out
    assert "111.334" in out


def test_show_latex(capsys):
    assert cli.main(["show", "passive", "--matrix", "B1", "--entry", "dz_wf,h_f", "--latex"]) == 0
    assert "\\frac{k_{wf}}{m_{wf}}" in capsys.readouterr().out


def test_unknown_names_list_valid_ones(capsys):
    assert cli.main(["show", "quarter-bus"]) == 2
    assert "invalid choice: 'quarter-bus' (choose from 'passive', 'slow-active'" \
        in capsys.readouterr().err
    assert cli.main(["show", "passive", "--matrix", "X"]) == 2
    assert "invalid choice: 'X' (choose from 'A', 'B1'" in capsys.readouterr().err
    assert cli.main(["show", "passive", "--entry", "dz_b,nothing"]) == 2
    assert "unknown column 'nothing'" in capsys.readouterr().err


def _choices(parser):
    import argparse
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return set(sub.choices)


def test_every_command_module_configures_its_parser():
    import importlib
    import sys

    from symsusp import cli as cli_mod
    assert _choices(cli_mod.build_parser()) == set(cli_mod.COMMANDS)
    for command, (module, _help) in cli_mod.COMMANDS.items():
        parser = cli_mod.build_parser(command)
        sub = next(a for a in parser._actions if a.dest == "command")
        assert sub.choices[command].get_default("func") is not None, command
        assert sys.modules[module] is importlib.import_module(module)


def test_help_imports_no_command_module():
    import subprocess
    import sys

    code = ("import sys; from symsusp import cli; cli.build_parser(); "
            "loaded = [m for m in sys.modules if m.startswith('symsusp.cli.') or m in "
            "('control', 'sympy', 'casadi', 'matplotlib')]; assert not loaded, loaded")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_unknown_command_lists_every_command(capsys):
    from symsusp import cli as cli_mod
    assert cli_mod.main(["frobnicate"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'frobnicate'" in err and "reproduce" in err and "generate" in err


def test_robustness_commands_default_grid_is_the_analysis_default():
    from symsusp import robustness
    from symsusp.cli import robustness as cli_robustness

    assert cli_robustness.DEFAULT_POINTS == robustness.DEFAULT_OMEGA.size


def test_help_of_the_design_commands_does_not_import_the_numerical_stack():
    """``--help`` and usage errors answer at once: python-control stays unimported."""
    import subprocess
    import sys

    code = ("import sys; from symsusp import cli; cli.main([{!r}, '--help']); "
            "print('control' in sys.modules, 'matplotlib' in sys.modules)")
    for command in ("synthesize", "simulate", "robustness", "export", "sweep", "pareto",
                    "generate", "models", "plant", "show", "params", "reproduce", "thesis"):
        out = subprocess.run([sys.executable, "-c", code.format(command)], capture_output=True,
                             text=True, check=True).stdout.split()
        assert out[-2:] == ["False", "False"], command
