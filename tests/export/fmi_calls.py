"""An FMU instance driven call by call through FMPy's thin ctypes layer, with the FMU's log
messages captured (for the tests of the calling sequence, the log categories and the first
controller sample)."""

from pathlib import Path


class Instance:
    """One instance of the FMU at ``path`` (``kind``: 'CoSimulation' or 'ModelExchange').

    ``fmu`` is FMPy's ``FMU2Slave`` / ``FMU2Model`` (a call returning fmi2Error or worse raises
    ``fmpy.fmi1.FMICallException``); ``messages`` collects ``(status, category, text)`` of
    every message the FMU logs; ``vr`` maps variable names to value references.
    """

    def __init__(self, path, folder, kind="CoSimulation", logging=False, name="test"):
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Model,
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.description = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.messages = []
        unzipped = Path(folder) / name
        if not unzipped.exists():
            extract(str(path), str(unzipped))

        def log(environment, instance, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._log = fmi2CallbackLoggerTYPE(log)  # kept alive as long as the instance
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._log
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        interface = (self.description.coSimulation if kind == "CoSimulation"
                     else self.description.modelExchange)
        cls = FMU2Slave if kind == "CoSimulation" else FMU2Model
        self.fmu = cls(guid=self.description.guid, unzipDirectory=str(unzipped),
                       modelIdentifier=interface.modelIdentifier, instanceName=name)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging)

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def errors(self):
        """The texts logged with status fmi2Error (3), and forget them."""
        out = [text for status, _, text in self.messages if status == 3]
        self.messages.clear()
        return out

    def free(self):
        self.fmu.freeInstance()
