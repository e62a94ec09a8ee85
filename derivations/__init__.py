"""The symbolic side (sympy): model declarations, their derivation and the export to generated/.

Only ``symsusp generate`` and ``symsusp show`` import this package.  Modules, one concept each:

* :mod:`derivations.declaration` -- a model as one declaration (parameters, coordinates,
  bodies, points, springs, dampers, tyres on road tracks, actuators, element forces, outputs
  with roles);
* :mod:`derivations.registry` -- which declarations exist (``derivations/models/`` or a
  user's folder of model files);
* :mod:`derivations.units` -- unit strings parsed (pint) and stored as SI, dimensions of
  expressions;
* :mod:`derivations.checks` -- the checks of a declaration before it is derived (sign rules,
  outputs a role needs, dimensions, connected coordinates, the mass matrix);
* :mod:`derivations.lagrange` -- Lagrange's equations of a declaration, its equilibrium and
  its Jacobians;
* :mod:`derivations.uncertainty` -- the uncertain plant as an exact, minimal LFT;
* :mod:`derivations.export` -- CasADi functions, matrices and metadata into ``generated/``;
* :mod:`derivations.appendix`, :mod:`derivations.errata` -- the thesis' printed appendix,
  transcribed once, and its comparison with the derivation.
"""
