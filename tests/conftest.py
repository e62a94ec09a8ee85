"""Shared test configuration: tests are grouped by concern in sub-packages.

``derivations/`` the symbolic side, ``model/`` generated artefacts as numbers, ``numerics/``
synthesis, mu, simulation, ``study/`` designs, evaluation, robustness and the reproduction,
``cli/`` the commands and the docs, ``export/`` FMUs and C code (FMPy, the C compiler),
``architecture/`` layering and packaging.  Tests that take more than ~10 s are marked
``slow``: `pytest` deselects them, `pytest -m slow` runs them, and CI (`.ci/run`, the
README's command) runs both parts.
"""
