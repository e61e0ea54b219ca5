/* The paper's loop, mission -> hinf -> plant, lock-step at Ts, with each FMU's binary for this
 * platform loaded as an importer loads it (fmu_loader.h). Writes the rows lockstep.h describes
 * to OUT_CSV, with a header.
 *
 * loaded_loop OUT_CSV TS SAMPLES MISSION_DIR MISSION_GUID HINF_DIR HINF_GUID PLANT_DIR PLANT_GUID
 *             VR_PLANT_Q VR_PLANT_GAMMA VR_PLANT_DELTA VR_PLANT_Q0
 *             VR_CTRL_Q VR_CTRL_GAMMA VR_MISSION_Q_R VR_MISSION_DELTA Q0_1 ... Q0_9
 * Each *_DIR is an unzipped FMU; the arrays are contiguous value references from the first. */
#include <stdio.h>
#include <stdlib.h>

#include "fmu_loader.h"
#include "lockstep.h"

int main(int argc, char **argv)
{
    if (argc != 27) {
        fprintf(stderr, "usage: see the comment at the top of loaded_loop.c\n");
        return 2;
    }
    static const char *const ids[3] = {"mission", "hinf", "plant"};
    const fmi2CallbackFunctions cb = {.logger = stderr_logger, .allocateMemory = calloc, .freeMemory = free};
    LoopRefs refs;
    loop_refs(argv + 10, &refs);
    double q0[9];
    for (int i = 0; i < 9; i++) q0[i] = strtod(argv[18 + i], NULL);

    LoadedFmu fmus[3];
    const FmuApi *apis[3];
    fmi2Component insts[3] = {0};
    int loaded = 0, code = 0;
    for (; loaded < 3; loaded++)
        if (fmu_load(argv[4 + 2 * loaded], ids[loaded], &fmus[loaded])) break;
    for (int k = 0; k < loaded && !code; k++) {
        apis[k] = &fmus[k].api;
        /* FMI 2.0, 2.1.6: the resource URI may be given to an FMU without resources too */
        insts[k] = apis[k]->Instantiate(ids[k], fmi2CoSimulation, argv[5 + 2 * k], fmus[k].resource_uri,
                                        &cb, 0, 0);
        if (!insts[k]) code = 3;
    }
    if (loaded < 3) code = 3;
    FILE *out = code ? NULL : fopen(argv[1], "w");
    if (!code && !out) {
        perror(argv[1]);
        code = 2;
    }
    if (!code) {
        lockstep_header(out, ',');
        code = fly_lockstep(apis, insts, &refs, q0, strtod(argv[2], NULL), strtol(argv[3], NULL, 10), out, ',');
        if (fclose(out) != 0) code = code ? code : 2;
    }
    for (int k = 0; k < loaded; k++) {
        if (insts[k]) apis[k]->FreeInstance(insts[k]);
        fmu_unload(&fmus[k]);
    }
    return code;
}
