"""Run by an aarch64 Python under qemu-user (and by the host's for the reference): FMPy's own
FMI 2.0 loader, fmpy.fmi2.FMU2Slave, loads each unzipped FMU from the folder fmpy.platform
names and flies it for a few samples with its start values. It needs only fmpy and numpy, so
it reads no modelDescription (the caller passes the GUID and value references).

argv[1]: a JSON list of {"label", "dir", "guid", "id", "outputs": [vr, ...]}, argv[2]: steps.
Prints one JSON line per FMU: {"label", "platform", "outputs": [...]} or {"label", "error"}."""
import json
import sys

import fmpy
from fmpy.fmi2 import FMU2Slave

STEP = 0.004


def fly(case, steps):
    fmu = FMU2Slave(guid=case["guid"], unzipDirectory=case["dir"], modelIdentifier=case["id"],
                    instanceName=case["label"])
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    rows = []
    for k in range(steps):
        fmu.doStep(k * STEP, STEP)
        rows.append(list(fmu.getReal(case["outputs"])))
    fmu.terminate()
    fmu.freeInstance()
    return rows


def main():
    cases, steps = json.loads(sys.argv[1]), int(sys.argv[2])
    for case in cases:
        try:
            out = {"label": case["label"], "platform": fmpy.platform, "outputs": fly(case, steps)}
        except Exception as e:        # noqa: BLE001 (the message is the result)
            out = {"label": case["label"], "error": str(e)}
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
