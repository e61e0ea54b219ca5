#include <stdarg.h>
#include <stdlib.h>

#include "lockstep.h"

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

void loop_refs(char **argv, LoopRefs *r)
{
    fmi2ValueReference *arrays[8] = {r->plant_x, r->plant_gamma, r->plant_delta, r->plant_q0,
                                     r->ctrl_in, r->ctrl_gamma, r->mission_ref, r->mission_delta};
    const int sizes[8] = {18, 7, 9, 9, 39, 7, 21, 9};
    for (int k = 0; k < 8; k++) vr_range(arrays[k], (unsigned)strtoul(argv[k], NULL, 10), sizes[k]);
}

void lockstep_header(FILE *out, char sep)
{
    static const char *const groups[] = {"q", "qd", "Gamma", "q_r", "qd_r", "qdd_r"};
    static const int sizes[] = {9, 9, 7, 7, 7, 7};
    fputc('t', out);
    for (int g = 0; g < 6; g++)
        for (int i = 1; i <= sizes[g]; i++) fprintf(out, "%c%s[%d]", sep, groups[g], i);
    fputc('\n', out);
}

static void row(FILE *out, char sep, double t, const double *x, const double *gamma, const double *refs)
{
    fprintf(out, "%.17g", t);
    for (int i = 0; i < 18; i++) fprintf(out, "%c%.17g", sep, x[i]);
    for (int i = 0; i < 7; i++) fprintf(out, "%c%.17g", sep, gamma[i]);
    for (int i = 0; i < 21; i++) fprintf(out, "%c%.17g", sep, refs[i]);
    fputc('\n', out);
}

int fly_lockstep(const FmuApi *apis[3], fmi2Component insts[3], const LoopRefs *r,
                 const double q0[9], double Ts, long samples, FILE *out, char sep)
{
    const FmuApi *m = apis[0], *c = apis[1], *p = apis[2];
    fmi2Component mi = insts[0], ci = insts[1], pi = insts[2];
    for (int k = 0; k < 3; k++) {
        if (failed("fmi2SetupExperiment", apis[k]->SetupExperiment(insts[k], 0, 0, 0.0, 0, 0)) ||
            failed("fmi2EnterInitializationMode", apis[k]->EnterInitializationMode(insts[k])))
            return 4;
        if (k == 2 && failed("fmi2SetReal q0", p->SetReal(pi, r->plant_q0, 9, q0))) return 4;
        if (failed("fmi2ExitInitializationMode", apis[k]->ExitInitializationMode(insts[k])))
            return 4;
    }
    double x[18], refs[21], delta[9], ctrl[39], gamma[7];
    for (long k = 0; k <= samples; k++) {
        double t = k * Ts;
        if (failed("plant fmi2GetReal", p->GetReal(pi, r->plant_x, 18, x)) ||
            failed("mission fmi2GetReal", m->GetReal(mi, r->mission_ref, 21, refs)) ||
            failed("mission fmi2GetReal", m->GetReal(mi, r->mission_delta, 9, delta)))
            return 5;
        for (int i = 0; i < 18; i++) ctrl[i] = x[i];
        for (int i = 0; i < 21; i++) ctrl[18 + i] = refs[i];
        if (failed("controller fmi2SetReal", c->SetReal(ci, r->ctrl_in, 39, ctrl)) ||
            failed("controller fmi2GetReal", c->GetReal(ci, r->ctrl_gamma, 7, gamma)))
            return 5;
        row(out, sep, t, x, gamma, refs);
        if (k == samples) break;
        if (failed("plant fmi2SetReal", p->SetReal(pi, r->plant_gamma, 7, gamma)) ||
            failed("plant fmi2SetReal", p->SetReal(pi, r->plant_delta, 9, delta)))
            return 5;
        for (int j = 0; j < 3; j++)
            if (failed("fmi2DoStep", apis[j]->DoStep(insts[j], t, Ts, 1))) return 6;
    }
    return 0;
}

void stderr_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}
