/* Hostile callers against the FMUs linked into one program (built with ASan and UBSan by
 * tests/test_sanitizers.py): first the targeted calls of known defects, then seeded random
 * call sequences (wrong states, unknown value references, NULL arrays, NaN, huge and tiny
 * values, steps off the grid, FMU states: reused, stale, foreign, corrupted). Any sanitizer
 * report aborts the program; a status outside fmi2OK..fmi2Error or a broken promise below
 * exits 1. An FMU with continuous states (the plant) is driven through both interfaces: each
 * new instance is Model Exchange or co-simulation at random, and Model Exchange's calls join
 * the random ones; the others are asked for Model Exchange too, and must refuse it.
 * Prints "calls N" at the end.
 *
 * hostile_calls SEED CALLS_PER_FMU MISSION_URI then, for plant, each controller of
 *               CONTROLLER_FMUS (fmu_api.h) and mission in turn,
 *               GUID N_REAL VR_H_INT N_STATES VR_FIRST_STATE VR_LAST_DERIVATIVE N_EVENT_INDICATORS
 *               [-v]   (-v: print the FMUs' log; 0 where an FMU has no such variable) */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_api.h"

#define N_SLOTS 4
#define BUFFER_BYTES 16384

static long calls = 0;
static int quiet = 1;
static uint64_t rng_state;

static uint64_t next_random(void)   /* splitmix64 */
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

static unsigned pick(unsigned n) { return (unsigned)(next_random() % n); }

static const double VALUES[] = {0.0, 1.0, -1.0, 1e-3, 2.5e-3, 1e308, -1e308, NAN, INFINITY,
                                -INFINITY, 5e-324, 0.004, 0.02, 6e-3, 1e-15, 1e-6, 3.0};
#define N_VALUES (sizeof VALUES / sizeof VALUES[0])

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    if (quiet) return;
    fprintf(stderr, "[%s %d %s] ", name, (int)status, category);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions callbacks = {.logger = logger, .allocateMemory = calloc,
                                                .freeMemory = free};

static int failures = 0;

static fmi2Status check(fmi2Status s, const char *what)
{
    calls++;
    if (s < fmi2OK || s > fmi2Error) {
        fprintf(stderr, "%s returned the status %d\n", what, (int)s);
        failures++;
    }
    return s;
}

static void expect(int ok, const char *what)
{
    if (!ok) {
        fprintf(stderr, "broken promise: %s\n", what);
        failures++;
    }
}

#define PER_FMU 7
#define MAX_STATES 64

typedef struct {
    const FmuApi *api;
    const char *guid;
    const char *uri;
    unsigned n_real;
    fmi2ValueReference h_int;   /* the plant's */
    size_t n_states;            /* Model Exchange: 0 for co-simulation only */
    fmi2ValueReference first_state, last_derivative;
    size_t n_indicators;
} Target;

static fmi2Component instantiate_as(const Target *t, fmi2Type type, const char *guid, const char *uri)
{
    calls++;
    return t->api->Instantiate(t->api->id, type, guid, uri, &callbacks, 0, 0);
}

static fmi2Component instantiate(const Target *t, const char *guid, const char *uri)
{
    return instantiate_as(t, fmi2CoSimulation, guid, uri);
}

static fmi2Component ready_as(const Target *t, fmi2Type type)
{
    fmi2Component c = instantiate_as(t, type, t->guid, t->uri);
    if (!c) return NULL;
    check(t->api->SetupExperiment(c, 0, 0, 0.0, 0, 0), "fmi2SetupExperiment");
    check(t->api->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    check(t->api->ExitInitializationMode(c), "fmi2ExitInitializationMode");
    return c;
}

static fmi2Component ready(const Target *t) { return ready_as(t, fmi2CoSimulation); }

/* ---- the targeted calls ------------------------------------------------------------- */

static void targeted(const Target *t, const Target *other)
{
    const FmuApi *f = t->api;
    fmi2Component c = ready(t);
    expect(c != NULL, "a ready instance");
    if (!c) return;

    /* fmi2DeSerializeFMUstate must not write through the pointer it is handed */
    fmi2FMUstate s = NULL;
    size_t size = 0;
    static unsigned char decoy[BUFFER_BYTES], data[BUFFER_BYTES], before[BUFFER_BYTES];
    memset(decoy, 0xab, sizeof decoy);
    memcpy(before, decoy, sizeof decoy);
    check(f->GetFMUstate(c, &s), "fmi2GetFMUstate");
    check(f->SerializedFMUstateSize(c, s, &size), "fmi2SerializedFMUstateSize");
    expect(size > 0 && size <= BUFFER_BYTES, "a state size");
    check(f->SerializeFMUstate(c, s, (fmi2Byte *)data, size), "fmi2SerializeFMUstate");
    fmi2FMUstate handed = decoy;
    expect(check(f->DeSerializeFMUstate(c, (fmi2Byte *)data, size, &handed), "deserialize") ==
               fmi2OK && handed != (fmi2FMUstate)decoy && memcmp(decoy, before, sizeof decoy) == 0,
           "fmi2DeSerializeFMUstate allocates, never writes through *FMUstate");

    /* a pointer that is not one of this instance's states is refused */
    fmi2FMUstate foreign[3] = {decoy, NULL, NULL};
    fmi2Component o = ready(other);
    if (o) check(other->api->GetFMUstate(o, &foreign[1]), "fmi2GetFMUstate");
    fmi2FMUstate freed = NULL;
    check(f->GetFMUstate(c, &freed), "fmi2GetFMUstate");
    foreign[2] = freed;
    check(f->FreeFMUstate(c, &freed), "fmi2FreeFMUstate");
    for (int k = 0; k < 3; k++) {
        fmi2FMUstate p = foreign[k];
        if (!p) continue;
        check(f->Reset(c), "fmi2Reset");
        expect(check(f->SetFMUstate(c, p), "set foreign") == fmi2Error, "foreign set refused");
        check(f->Reset(c), "fmi2Reset");
        expect(check(f->FreeFMUstate(c, &p), "free foreign") == fmi2Error && p == foreign[k],
               "foreign free refused");
        check(f->Reset(c), "fmi2Reset");
        expect(check(f->SerializeFMUstate(c, p, (fmi2Byte *)data, size), "serialize foreign") ==
                   fmi2Error, "foreign serialize refused");
    }
    if (o) other->api->FreeInstance(o);   /* frees foreign[1] with it */

    /* an all-NaN payload behind a valid header is refused */
    double nan = NAN;
    for (size_t k = 120; k + sizeof nan <= size; k += sizeof nan) memcpy(data + k, &nan, sizeof nan);
    fmi2FMUstate got = NULL;
    check(f->Reset(c), "fmi2Reset");
    expect(check(f->DeSerializeFMUstate(c, (fmi2Byte *)data, size, &got), "deserialize NaN") ==
               fmi2Error, "NaN payload refused");

    /* states the caller never frees: three more, left to fmi2FreeInstance (LeakSanitizer) */
    fmi2FMUstate left[3] = {NULL, NULL, NULL};
    for (int k = 0; k < 3; k++) check(f->GetFMUstate(c, &left[k]), "fmi2GetFMUstate");

    /* after fmi2Terminate: no step, no set, no new initialization; getters allowed */
    check(f->Reset(c), "fmi2Reset");
    f->FreeInstance(c);
    c = ready(t);
    if (!c) return;
    fmi2ValueReference vr0 = 0;
    double value = 0;
    check(f->Terminate(c), "fmi2Terminate");
    expect(check(f->DoStep(c, 0.0, 1e-3, 1), "step after terminate") == fmi2Error,
           "fmi2DoStep refused after fmi2Terminate");
    check(f->Reset(c), "fmi2Reset");
    f->FreeInstance(c);
    c = ready(t);
    if (!c) return;
    check(f->Terminate(c), "fmi2Terminate");
    expect(check(f->GetReal(c, &vr0, 1, &value), "get after terminate") == fmi2OK,
           "fmi2GetReal allowed after fmi2Terminate");
    expect(check(f->SetReal(c, &vr0, 1, &value), "set after terminate") == fmi2Error,
           "fmi2SetReal refused after fmi2Terminate");
    f->FreeInstance(c);

    /* log categories: a list, no list, an unknown name, a NULL name */
    c = ready(t);
    if (!c) return;
    const char *good[2] = {"logEvents", "logAll"}, *bad[2] = {"logEvents", NULL};
    expect(check(f->SetDebugLogging(c, 1, 2, good), "logging") == fmi2OK, "categories");
    expect(check(f->SetDebugLogging(c, 0, 0, NULL), "logging") == fmi2OK, "no categories");
    expect(check(f->SetDebugLogging(c, 1, 2, bad), "logging") == fmi2Error, "NULL category");
    const char *standard[2] = {"logStatusWarning", "logStatusDiscard"};
    expect(check(f->SetDebugLogging(c, 1, 2, standard), "logging") == fmi2OK, "standard categories");
    f->FreeInstance(c);

    /* at an epoch start time: a step, the point it started from refused, a step too short */
    c = instantiate(t, t->guid, t->uri);
    if (!c) return;
    check(f->SetupExperiment(c, 0, 0, 1.7e9, 0, 0), "fmi2SetupExperiment");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    check(f->ExitInitializationMode(c), "fmi2ExitInitializationMode");
    expect(check(f->DoStep(c, 1.7e9, 1e-3, 1), "step at 1.7e9") == fmi2OK, "a step at 1.7e9 s");
    expect(check(f->DoStep(c, 1.7e9, 1e-3, 1), "stale point") == fmi2Error,
           "the point the last step started from refused at 1.7e9 s");
    check(f->Reset(c), "fmi2Reset");
    check(f->SetupExperiment(c, 0, 0, 1.7e9, 0, 0), "fmi2SetupExperiment");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    check(f->ExitInitializationMode(c), "fmi2ExitInitializationMode");
    expect(check(f->DoStep(c, 1.7e9, 1e-5, 1), "short step") == fmi2Error,
           "a step too short to resolve at 1.7e9 s refused");
    f->FreeInstance(c);
}

static void targeted_plant(const Target *t)
{
    const FmuApi *f = t->api;
    fmi2Component c = instantiate(t, t->guid, t->uri);
    if (!c) return;
    /* h_int has a minimum, and one step a bounded number of RK4 steps */
    fmi2ValueReference h_int_vr = t->h_int;
    double tiny = 1e-15, smallest = 1e-6;
    expect(check(f->SetReal(c, &h_int_vr, 1, &tiny), "h_int") == fmi2Error, "h_int = 1e-15 refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->SetReal(c, &h_int_vr, 1, &smallest), "h_int");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    expect(check(f->DoStep(c, 0.0, 20.0, 1), "long step") == fmi2Error, "2e7 RK4 steps refused");
    f->FreeInstance(c);
}

static void targeted_mission(const Target *t)
{
    static const char *uris[] = {"file:///tmp/x%4", "file:///tmp/x%", "file:///tmp/%00/x",
                                 "file:///tmp/%zz", "http://example.org/", "", NULL};
    for (size_t k = 0; k < sizeof uris / sizeof uris[0]; k++) {
        fmi2Component c = instantiate(t, t->guid, uris[k]);
        expect(c == NULL, "a malformed resource URI refused");
        if (c) t->api->FreeInstance(c);
    }
}

/* fmi2GetDirectionalDerivative on a controller: q[1] is its first input (value reference 0) and
   Gamma[1] its first output, after the 39 inputs (cosim/fmubuild/controller_variables.py). */
#define CTRL_VR_Q1 0u
#define CTRL_VR_GAMMA1 39u
#define CTRL_VR_TS 53u     /* after Gamma[1..7] and e[1..7] */

static void targeted_derivatives(const Target *t, fmi2Component c)
{
    const FmuApi *f = t->api;
    fmi2ValueReference unknown[2] = {CTRL_VR_GAMMA1, CTRL_VR_GAMMA1 + 1}, known[2] = {CTRL_VR_Q1, CTRL_VR_Q1};
    double both[2] = {1.0, 0.0}, seed[2] = {1.0, 1.0}, out[2] = {0.0, 0.0}, nan = NAN;
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, known, 1, both, both), "dd aliased") ==
               fmi2OK, "seed and result may be one array");
    expect(check(f->GetDirectionalDerivative(c, NULL, 0, NULL, 0, NULL, NULL), "dd empty") == fmi2OK,
           "no unknowns, no knowns");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, known, SIZE_MAX, seed, out), "dd huge") ==
               fmi2Error, "more knowns than variables refused before reading them");
    check(f->Reset(c), "fmi2Reset");
    check(f->SetupExperiment(c, 0, 0, 0.0, 0, 0), "fmi2SetupExperiment");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, known, 1, seed, out), "dd instantiated") ==
               fmi2Error, "refused before initialization");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, known, 2, seed, out), "dd twice") ==
               fmi2Error, "a known listed twice refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, known, 1, &nan, out), "dd NaN") ==
               fmi2Error, "a NaN seed refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    expect(check(f->GetDirectionalDerivative(c, known, 1, unknown, 1, seed, out), "dd swapped") ==
               fmi2Error, "an input as unknown refused");
    /* a parameter is a known in initialization mode, and only there */
    fmi2ValueReference ts = CTRL_VR_TS;
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "fmi2EnterInitializationMode");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, &ts, 1, seed, out), "dd by Ts") == fmi2OK,
           "Ts a known in initialization mode");
    check(f->ExitInitializationMode(c), "fmi2ExitInitializationMode");
    expect(check(f->GetDirectionalDerivative(c, unknown, 2, &ts, 1, seed, out), "dd by Ts later") ==
               fmi2Error, "Ts refused as a known after initialization");
}

static void targeted_controller(const Target *t)
{
    fmi2Component c = ready(t);
    if (!c) return;
    expect(check(t->api->DoStep(c, 0.0, 0.02, 1), "step over 5 samples") == fmi2OK,
           "a step spanning samples");
    expect(check(t->api->DoStep(c, 0.02, 0.006, 1), "step ending between samples") == fmi2OK,
           "a step ending between samples");
    targeted_derivatives(t, c);
    t->api->FreeInstance(c);
}

/* Model Exchange on an FMU that has it: the state machine's refusals, each interface's
   functions refused on the other's instance, and an FMU state that only the other interface
   can be in. On one that has not, fmi2Instantiate refuses it. */
static void targeted_model_exchange(const Target *t)
{
    const FmuApi *f = t->api;
    if (t->n_states == 0) {
        fmi2Component c = instantiate_as(t, fmi2ModelExchange, t->guid, t->uri);
        expect(c == NULL, "Model Exchange refused by a co-simulation-only FMU");
        if (c) f->FreeInstance(c);
        return;
    }
    double x[MAX_STATES], dx[MAX_STATES], z[MAX_STATES], nan = NAN, one = 1.0, d = 0;
    fmi2EventInfo info;
    fmi2Boolean enter = 1, stop = 1;
    fmi2Component c = ready_as(t, fmi2ModelExchange);
    expect(c != NULL, "a Model Exchange instance");
    if (!c) return;
    expect(check(f->DoStep(c, 0.0, 1e-3, 1), "step in ME") == fmi2Error, "fmi2DoStep refused in ME");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    expect(check(f->GetContinuousStates(c, x, t->n_states), "x in init") == fmi2OK,
           "the initial states read in initialization mode");
    check(f->ExitInitializationMode(c), "exit");
    expect(check(f->SetContinuousStates(c, x, t->n_states), "x in event mode") == fmi2Error,
           "fmi2SetContinuousStates refused in event mode");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    expect(check(f->NewDiscreteStates(c, &info), "new discrete states") == fmi2OK &&
               !info.newDiscreteStatesNeeded && !info.terminateSimulation,
           "no discrete state, no event iteration");
    expect(check(f->NewDiscreteStates(c, NULL), "NULL event info") == fmi2Error, "NULL refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    check(f->EnterContinuousTimeMode(c), "continuous");
    expect(check(f->SetContinuousStates(c, x, t->n_states), "x") == fmi2OK &&
               check(f->GetDerivatives(c, dx, t->n_states), "dx") == fmi2OK &&
               check(f->GetEventIndicators(c, z, t->n_indicators), "z") == fmi2OK &&
               check(f->CompletedIntegratorStep(c, 1, &enter, &stop), "completed") == fmi2OK &&
               !enter && !stop,
           "continuous-time mode: states, derivatives, indicators, a completed step");
    fmi2ValueReference state = t->first_state, derivative = t->last_derivative;
    expect(check(f->GetDirectionalDerivative(c, &derivative, 1, &state, 1, &one, &d), "dd ME") ==
               fmi2OK, "a derivative's derivative with respect to a state");
    expect(check(f->SetTime(c, nan), "NaN time") == fmi2Error, "a NaN time refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    check(f->EnterContinuousTimeMode(c), "continuous");
    x[0] = nan;
    expect(check(f->SetContinuousStates(c, x, t->n_states), "NaN state") == fmi2Error,
           "a NaN state refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    check(f->EnterContinuousTimeMode(c), "continuous");
    expect(check(f->GetDerivatives(c, dx, t->n_states + 1), "nx + 1") == fmi2Error,
           "a wrong nx refused");
    check(f->Reset(c), "fmi2Reset");
    check(f->EnterInitializationMode(c), "enter");
    check(f->ExitInitializationMode(c), "exit");
    check(f->EnterContinuousTimeMode(c), "continuous");
    expect(check(f->SetReal(c, &t->h_int, 1, &one), "parameter between events") == fmi2Error,
           "a parameter refused in continuous-time mode");

    /* a co-simulation instance: Model Exchange's functions refused, and its stepping state
       refused by the Model Exchange instance */
    fmi2Component cs = ready(t);
    if (cs) {
        static unsigned char data[BUFFER_BYTES];
        fmi2FMUstate s = NULL, got = NULL;
        size_t size = 0;
        expect(check(f->GetDerivatives(cs, dx, t->n_states), "ME call on CS") == fmi2Error,
               "fmi2GetDerivatives refused on a co-simulation instance");
        f->FreeInstance(cs);
        cs = ready(t);
        if (cs) {
            expect(check(f->GetDirectionalDerivative(cs, &derivative, 1, &state, 1, &one, &d),
                         "dd CS") == fmi2Error, "no directional derivative in co-simulation");
            check(f->Reset(cs), "fmi2Reset");
            check(f->EnterInitializationMode(cs), "enter");
            check(f->ExitInitializationMode(cs), "exit");
            check(f->GetFMUstate(cs, &s), "fmi2GetFMUstate");
            check(f->SerializedFMUstateSize(cs, s, &size), "size");
            if (size <= BUFFER_BYTES) {
                check(f->SerializeFMUstate(cs, s, (fmi2Byte *)data, size), "serialize");
                check(f->Reset(c), "fmi2Reset");
                expect(check(f->DeSerializeFMUstate(c, (fmi2Byte *)data, size, &got),
                             "CS state into ME") == fmi2Error,
                       "a co-simulation step state refused by Model Exchange");
            }
            f->FreeInstance(cs);
        }
    }
    f->FreeInstance(c);
}

/* ---- random call sequences ---------------------------------------------------------- */

static double any_value(void) { return VALUES[pick(N_VALUES)]; }

/* A state vector for fmi2SetContinuousStates: mostly near hover, sometimes hostile. */
static void any_states(double *x, size_t n)
{
    for (size_t i = 0; i < n; i++) x[i] = pick(4) ? 0.3 * ((double)pick(2001) / 1000.0 - 1.0) : any_value();
    if (n > 5 && pick(2)) x[5] = 1.0 + x[5];   /* z: above the floor, or in it */
}

static fmi2Component random_instance(const Target *t, const char *guid)
{
    /* Every FMU is asked for Model Exchange now and then; only one with states accepts. */
    fmi2Type type = pick(t->n_states ? 2 : 8) == 0 ? fmi2ModelExchange : fmi2CoSimulation;
    return instantiate_as(t, type, guid, t->uri);
}

static void random_calls(const Target *t, long n)
{
    const FmuApi *f = t->api;
    fmi2Component c = random_instance(t, t->guid);
    fmi2FMUstate slots[N_SLOTS] = {NULL, NULL, NULL, NULL};
    fmi2FMUstate stale = NULL;
    static unsigned char data[BUFFER_BYTES];
    size_t data_size = 0;
    double now = 0;
    for (long i = 0; i < n; i++) {
        if (!c) {
            c = random_instance(t, pick(8) ? t->guid : "{bad}");
            for (int k = 0; k < N_SLOTS; k++) slots[k] = NULL;   /* freed with the old instance */
            stale = NULL;
            continue;
        }
        fmi2ValueReference vr[3];
        double values[3];
        fmi2Boolean bools[3];
        for (int k = 0; k < 3; k++) {
            vr[k] = pick(t->n_real + 5);
            values[k] = any_value();
            bools[k] = (fmi2Boolean)pick(3);
        }
        size_t nvr = pick(4);
        unsigned slot = pick(N_SLOTS);
        fmi2FMUstate *s = &slots[slot];
        static double x[MAX_STATES];
        size_t nx = pick(4) ? t->n_states : pick(MAX_STATES);   /* the buffers hold any of them */
        size_t nz = pick(4) ? t->n_indicators : pick(MAX_STATES);
        switch (pick(28)) {
        case 0: check(f->SetupExperiment(c, (fmi2Boolean)pick(2), any_value(), any_value(),
                                         (fmi2Boolean)pick(2), any_value()), "setup"); break;
        case 1: check(f->EnterInitializationMode(c), "enter"); break;
        case 2: check(f->ExitInitializationMode(c), "exit"); now = 0; break;
        case 3: case 4: check(f->SetReal(c, vr, nvr, values), "setReal"); break;
        case 5: check(f->GetReal(c, vr, nvr, values), "getReal"); break;
        case 6: case 7: {
            double h = pick(2) ? any_value() : (double)(1 + pick(20)) * 1e-3;
            double at = pick(5) ? now : any_value();
            if (check(f->DoStep(c, at, h, (fmi2Boolean)pick(2)), "doStep") <= fmi2Warning)
                now = at + h;
            break;
        }
        case 8: check(f->Terminate(c), "terminate"); break;
        case 9: check(f->Reset(c), "reset"); now = 0; break;
        case 10: check(f->GetFMUstate(c, s), "getFMUstate"); break;
        case 11: check(f->SetFMUstate(c, pick(6) ? *s : stale), "setFMUstate"); break;
        case 12: check(f->SetReal(c, NULL, 2, NULL), "setReal NULL"); break;
        case 13: check(f->SerializedFMUstateSize(c, *s, &data_size), "size");
                 if (data_size > BUFFER_BYTES) data_size = 0;
                 break;
        case 14: check(f->SerializeFMUstate(c, *s, (fmi2Byte *)data, pick(2) ? data_size :
                                            pick(BUFFER_BYTES)), "serialize"); break;
        case 15: {
            /* corrupt one byte, or a double, or the length; hand a live slot as *FMUstate */
            size_t size = data_size;
            if (size > 0 && pick(2)) data[pick((unsigned)size)] ^= (unsigned char)(1u << pick(8));
            if (size >= 128 && pick(3) == 0) {
                double v = any_value();
                memcpy(data + 120 + 8 * pick((unsigned)(size - 120) / 8), &v, sizeof v);
            }
            if (pick(4) == 0) size = pick((unsigned)size + 16);
            fmi2FMUstate out = *s;
            if (check(f->DeSerializeFMUstate(c, (fmi2Byte *)data, size, &out), "deserialize") ==
                fmi2OK)
                *s = out;   /* the old one stays the instance's, freed with it */
            break;
        }
        case 16: {
            fmi2FMUstate was = *s;
            if (check(f->FreeFMUstate(c, s), "free") == fmi2OK && was) stale = was;
            break;
        }
        case 17: check(f->SetBoolean(c, vr, nvr, bools), "setBoolean"); break;
        case 18: check(f->GetBoolean(c, vr, nvr, bools), "getBoolean"); break;
        case 19: {
            const char *names[3] = {"logEvents", pick(2) ? "logAll" : "logNothing",
                                    pick(4) ? "logStatusError" : NULL};
            check(f->SetDebugLogging(c, (fmi2Boolean)pick(2), pick(4), pick(8) ? names : NULL),
                  "logging");
            break;
        }
        case 20: {
            fmi2Status st;
            fmi2Real r;
            fmi2Integer in;
            fmi2Boolean b;
            fmi2String str;
            fmi2StatusKind kind = (fmi2StatusKind)pick(4);
            check(f->GetStatus(c, kind, &st), "status");
            check(f->GetRealStatus(c, kind, pick(4) ? &r : NULL), "realStatus");
            check(f->GetIntegerStatus(c, kind, &in), "integerStatus");
            check(f->GetBooleanStatus(c, kind, pick(4) ? &b : NULL), "booleanStatus");
            check(f->GetStringStatus(c, kind, &str), "stringStatus");
            break;
        }
        case 21: {
            fmi2Integer ints[3] = {0, 1, 2};
            fmi2String strs[3] = {"a", "b", "c"};
            check(f->GetInteger(c, vr, nvr, pick(2) ? ints : NULL), "getInteger");
            check(f->SetInteger(c, vr, nvr, ints), "setInteger");
            check(f->GetString(c, vr, nvr, pick(2) ? strs : NULL), "getString");
            check(f->SetString(c, vr, nvr, strs), "setString");
            break;
        }
        case 22: {
            fmi2Integer order[3] = {1, 1, 1};
            check(f->GetDirectionalDerivative(c, vr, nvr, vr, nvr, values, values), "dd");
            check(f->SetRealInputDerivatives(c, vr, nvr, order, values), "setDerivatives");
            check(f->GetRealOutputDerivatives(c, vr, nvr, order, values), "getDerivatives");
            check(f->CancelStep(c), "cancel");
            break;
        }
        case 24: {
            fmi2EventInfo info;
            check(f->EnterEventMode(c), "enterEventMode");
            check(f->NewDiscreteStates(c, pick(8) ? &info : NULL), "newDiscreteStates");
            check(f->EnterContinuousTimeMode(c), "enterContinuousTimeMode");
            break;
        }
        case 25: {
            fmi2Boolean enter, stop;
            check(f->SetTime(c, pick(3) ? now + 1e-3 * pick(10) : any_value()), "setTime");
            check(f->CompletedIntegratorStep(c, (fmi2Boolean)pick(2), pick(8) ? &enter : NULL,
                                             pick(8) ? &stop : NULL), "completedIntegratorStep");
            break;
        }
        case 26:
            any_states(x, MAX_STATES);
            check(f->SetContinuousStates(c, pick(16) ? x : NULL, nx), "setContinuousStates");
            check(f->GetDerivatives(c, pick(16) ? x : NULL, nx), "getDerivatives");
            break;
        case 27:
            check(f->GetContinuousStates(c, pick(16) ? x : NULL, nx), "getContinuousStates");
            check(f->GetEventIndicators(c, pick(16) ? x : NULL, nz), "getEventIndicators");
            check(f->GetNominalsOfContinuousStates(c, pick(16) ? x : NULL, nx), "nominals");
            break;
        default:
            calls++;
            f->FreeInstance(c);   /* states the caller held are freed with it */
            c = NULL;
        }
    }
    if (c) {
        calls++;
        f->FreeInstance(c);
    }
}

int main(int argc, char **argv)
{
    const FmuApi *apis[] = {&fmu_plant, CONTROLLER_FMUS(FMU_API_ADDRESS) &fmu_mission};
    enum { N_FMUS = sizeof apis / sizeof apis[0] };
    if (argc != 4 + N_FMUS * PER_FMU && argc != 5 + N_FMUS * PER_FMU) {
        fprintf(stderr, "usage: see the comment at the top of hostile_calls.c\n");
        return 2;
    }
    rng_state = strtoull(argv[1], NULL, 10);
    quiet = argc != 5 + N_FMUS * PER_FMU;
    long per_fmu = atol(argv[2]);
    const char *mission_uri = argv[3];
    Target targets[N_FMUS];
    for (int k = 0; k < N_FMUS; k++) {
        targets[k].api = apis[k];
        char **a = argv + 4 + PER_FMU * k;
        targets[k].guid = a[0];
        targets[k].n_real = (unsigned)atol(a[1]);
        targets[k].h_int = (fmi2ValueReference)atol(a[2]);
        targets[k].n_states = (size_t)atol(a[3]);
        targets[k].first_state = (fmi2ValueReference)atol(a[4]);
        targets[k].last_derivative = (fmi2ValueReference)atol(a[5]);
        targets[k].n_indicators = (size_t)atol(a[6]);
        if (targets[k].n_states > MAX_STATES || targets[k].n_indicators > MAX_STATES) {
            fprintf(stderr, "more than %d states or event indicators\n", MAX_STATES);
            return 2;
        }
        targets[k].uri = k == N_FMUS - 1 ? mission_uri : "";
    }
    for (int k = 0; k < N_FMUS; k++) targeted(&targets[k], &targets[(k + 1) % N_FMUS]);
    targeted_plant(&targets[0]);
    for (int k = 1; k < N_FMUS - 1; k++) targeted_controller(&targets[k]);
    targeted_mission(&targets[N_FMUS - 1]);
    for (int k = 0; k < N_FMUS; k++) targeted_model_exchange(&targets[k]);
    for (int k = 0; k < N_FMUS; k++) random_calls(&targets[k], per_fmu);
    printf("calls %ld\nfailures %d\n", calls, failures);
    return failures ? 1 : 0;
}
