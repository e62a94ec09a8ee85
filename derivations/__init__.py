"""Symbolic model definitions (sympy).  Only ``symsusp generate`` and ``symsusp show`` import this.

Modules, one concept each:

* :mod:`derivations.symbols` -- the sympy symbols, named and ordered after :mod:`symsusp.model.names`;
* :mod:`derivations.halfcar` -- kinematics, energies, dissipation and generalized forces of
  the 4-DOF half car, and its Euler-Lagrange equations;
* :mod:`derivations.actuators` -- the slow-active low-pass and the full-active lag;
* :mod:`derivations.models` -- the model variants as first-order systems with outputs,
  their static equilibrium and their Jacobians.
"""
