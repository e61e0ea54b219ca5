/* The paper's loop, mission -> hinf -> plant, lock-step at Ts, in one program linking the
 * sources of all four FMUs (the winf one too, to show all four link). Prints, after each
 * sample, the time and the plant's q and qd.
 *
 * closed_loop GUID_MISSION GUID_HINF GUID_PLANT MISSION_RESOURCE_URI TS SAMPLES
 *             VR_PLANT_Q VR_PLANT_GAMMA VR_PLANT_DELTA VR_PLANT_Q0
 *             VR_CTRL_Q VR_CTRL_GAMMA VR_MISSION_Q_R VR_MISSION_DELTA
 * with q0[9] on stdin. The arrays are contiguous value references from the first given. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmu_api.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static int failed(const char *what, fmi2Status status)
{
    if (status <= fmi2Warning) return 0;
    fprintf(stderr, "%s returned %d\n", what, (int)status);
    return 1;
}

static void vr_range(fmi2ValueReference *vr, unsigned first, int n)
{
    for (int i = 0; i < n; i++) vr[i] = first + (unsigned)i;
}

int main(int argc, char **argv)
{
    if (argc != 15) {
        fprintf(stderr, "usage: see the comment at the top of closed_loop.c\n");
        return 2;
    }
    const fmi2CallbackFunctions cb = {.logger = logger, .allocateMemory = calloc, .freeMemory = free};
    const double Ts = atof(argv[5]);
    const long samples = atol(argv[6]);
    fmi2ValueReference plant_x[18], plant_gamma[7], plant_delta[9], plant_q0[9], ctrl_in[39],
        ctrl_gamma[7], mission_ref[21], mission_delta[9];
    vr_range(plant_x, (unsigned)atol(argv[7]), 18);
    vr_range(plant_gamma, (unsigned)atol(argv[8]), 7);
    vr_range(plant_delta, (unsigned)atol(argv[9]), 9);
    vr_range(plant_q0, (unsigned)atol(argv[10]), 9);
    vr_range(ctrl_in, (unsigned)atol(argv[11]), 39);
    vr_range(ctrl_gamma, (unsigned)atol(argv[12]), 7);
    vr_range(mission_ref, (unsigned)atol(argv[13]), 21);
    vr_range(mission_delta, (unsigned)atol(argv[14]), 9);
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
    for (int k = 0; k < 3; k++) {
        if (failed("fmi2SetupExperiment", apis[k]->SetupExperiment(insts[k], 0, 0, 0.0, 0, 0)) ||
            failed("fmi2EnterInitializationMode", apis[k]->EnterInitializationMode(insts[k])))
            return 4;
        if (k == 2 && failed("fmi2SetReal q0", p->SetReal(pi, plant_q0, 9, q0))) return 4;
        if (failed("fmi2ExitInitializationMode", apis[k]->ExitInitializationMode(insts[k])))
            return 4;
    }
    double x[18], refs[21], delta[9], ctrl[39], gamma[7];
    for (long k = 0; k <= samples; k++) {
        double t = k * Ts;
        if (failed("plant fmi2GetReal", p->GetReal(pi, plant_x, 18, x)) ||
            failed("mission fmi2GetReal", m->GetReal(mi, mission_ref, 21, refs)) ||
            failed("mission fmi2GetReal", m->GetReal(mi, mission_delta, 9, delta)))
            return 5;
        printf("%.17g", t);
        for (int i = 0; i < 18; i++) printf(" %.17g", x[i]);
        printf("\n");
        if (k == samples) break;
        for (int i = 0; i < 18; i++) ctrl[i] = x[i];
        for (int i = 0; i < 21; i++) ctrl[18 + i] = refs[i];
        if (failed("hinf fmi2SetReal", c->SetReal(ci, ctrl_in, 39, ctrl)) ||
            failed("hinf fmi2GetReal", c->GetReal(ci, ctrl_gamma, 7, gamma)) ||
            failed("plant fmi2SetReal", p->SetReal(pi, plant_gamma, 7, gamma)) ||
            failed("plant fmi2SetReal", p->SetReal(pi, plant_delta, 9, delta)))
            return 5;
        for (int j = 0; j < 3; j++)
            if (failed("fmi2DoStep", apis[j]->DoStep(insts[j], t, Ts, 1))) return 6;
    }
    for (int j = 0; j < 3; j++) apis[j]->FreeInstance(insts[j]);
    return 0;
}
