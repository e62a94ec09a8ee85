"""Export into the automotive tool chain: FMI 2.0 FMUs and dependency-free C.

* :func:`symsusp.export.fmu.build_fmu`: an FMU (model exchange and co-simulation) of a
  model's nonlinear equations, optionally with a discretized H-infinity controller inside;
* :mod:`symsusp.export.description`: its variables and ``modelDescription.xml``;
* :func:`symsusp.export.ccode.export_controller`: a discrete controller as C99.

This layer sits between the command line and the study (it reads the stored designs).
"""

__all__ = ["fmu", "description", "ccode"]
