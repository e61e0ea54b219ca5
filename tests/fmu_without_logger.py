"""Run by tests/test_fmu_without_logger.py in its own process (a crash must not take pytest with
it): the FMU at argv[1] instantiated with callbacks whose logger is NULL, which FMI 2.0 allows
an importer to pass, then refused calls that log. Prints each call's status."""
import sys

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)


def status_of(call):
    try:
        call()
        return 0
    except FMICallException as e:
        return e.status


def main(path):
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="no-logger")
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE()            # NULL
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.stepFinished = fmi2StepFinishedTYPE()
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    print("doStep before initialization:", status_of(lambda: fmu.doStep(0.0, 1e-3)), flush=True)
    print("debug logging with an unknown category:",
          status_of(lambda: fmu.setDebugLogging(True, ["noSuchCategory"])), flush=True)
    print("reset:", status_of(fmu.reset), flush=True)
    fmu.freeInstance()
    print("done", flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
