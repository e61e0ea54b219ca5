/* The paper's loop, mission -> hinf -> plant, lock-step at Ts, in one program linking the
 * sources of all four FMUs (the winf one too, to show all four link). Prints, after each
 * sample, the row lockstep.h describes (t, the plant's q and qd, ...), space separated.
 *
 * closed_loop GUID_MISSION GUID_HINF GUID_PLANT MISSION_RESOURCE_URI TS SAMPLES
 *             VR_PLANT_Q VR_PLANT_GAMMA VR_PLANT_DELTA VR_PLANT_Q0
 *             VR_CTRL_Q VR_CTRL_GAMMA VR_MISSION_Q_R VR_MISSION_DELTA
 * with q0[9] on stdin. The arrays are contiguous value references from the first given. */
#include <stdio.h>
#include <stdlib.h>

#include "fmu_api.h"
#include "lockstep.h"

int main(int argc, char **argv)
{
    if (argc != 15) {
        fprintf(stderr, "usage: see the comment at the top of closed_loop.c\n");
        return 2;
    }
    const fmi2CallbackFunctions cb = {.logger = stderr_logger, .allocateMemory = calloc, .freeMemory = free};
    LoopRefs refs;
    loop_refs(argv + 7, &refs);
    double q0[9];
    for (int i = 0; i < 9; i++)
        if (scanf("%lf", &q0[i]) != 1) return 2;

    const FmuApi *m = &fmu_mission, *c = &fmu_hinf, *p = &fmu_plant;
    fmi2Component mi = m->Instantiate("mission", fmi2CoSimulation, argv[1], argv[4], &cb, 0, 0);
    fmi2Component ci = c->Instantiate("hinf", fmi2CoSimulation, argv[2], "", &cb, 0, 0);
    fmi2Component pi = p->Instantiate("plant", fmi2CoSimulation, argv[3], "", &cb, 0, 0);
    /* winf is linked too (its symbols must not clash); it is only instantiated and freed here */
    fmi2Component wi = fmu_winf.Instantiate("winf", fmi2CoSimulation, "", "", &cb, 0, 0);
    if (!mi || !ci || !pi || wi) return 3;   /* winf refuses the empty GUID, by design */
    const FmuApi *apis[3] = {m, c, p};
    fmi2Component insts[3] = {mi, ci, pi};
    int code = fly_lockstep(apis, insts, &refs, q0, atof(argv[5]), atol(argv[6]), stdout, ' ');
    for (int j = 0; j < 3; j++) apis[j]->FreeInstance(insts[j]);
    return code;
}
