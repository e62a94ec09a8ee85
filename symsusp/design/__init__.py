"""Control design inputs: the thesis' weighting filters and the generalized plants they build.

* :mod:`~symsusp.design.weights` -- the weights of thesis section 3.5 and eq. (3.9);
* :mod:`~symsusp.design.genplant` -- generalized plants for H-infinity synthesis and the
  physical closed loops of their controllers.
"""
