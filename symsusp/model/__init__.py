"""The model layer: what ``generated/`` holds, as numbers and named systems (no sympy).

* :mod:`~symsusp.model.names` -- names and orderings of every model's signals;
* :mod:`~symsusp.model.params` -- validated parameters with the thesis defaults;
* :mod:`~symsusp.model.plants` -- the CasADi functions, linear blocks and named plants;
* :mod:`~symsusp.model.uncertainty` -- the uncertain plant as an exact LFT;
* :mod:`~symsusp.model.generated` -- locating and verifying the artefacts.
"""
