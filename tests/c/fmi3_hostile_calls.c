/* Hostile callers against one FMU's FMI 3.0 twin linked into this program (built with ASan and
 * UBSan by tests/test_sanitizers.py): first targeted calls (a NULL instance to every function,
 * refused instantiations, wrong value references and counts, NULL arrays), then seeded random
 * call sequences over up to N_SLOTS instances (wrong states, unknown value references, counts
 * that do not match, NaN, huge and tiny values, steps off the grid, FMU states, derivatives,
 * Model Exchange calls on either interface). Any sanitizer report aborts the program; a status
 * outside fmi3OK..fmi3Error exits 1. Prints "calls N ok K refused E" at the end.
 *
 * fmi3_hostile_calls SEED CALLS TOKEN RESOURCE_PATH N_VARIABLES N_STATES [-v] */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define N_SLOTS 3
#define N_BUFFER 2048

static long calls = 0, ok = 0, refused = 0;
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
                                -INFINITY, 5e-324, 0.004, 0.02, 1e-15, 3.0};
#define N_VALUES (sizeof VALUES / sizeof VALUES[0])

static double value(void) { return VALUES[pick(N_VALUES)]; }

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    (void)env;
    if (!quiet) fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static void check(fmi3Status s, const char *what)
{
    calls++;
    ok += s == fmi3OK;
    refused += s == fmi3Error;
    if ((int)s < (int)fmi3OK || (int)s > (int)fmi3Error) {
        printf("illegal status %d from %s\n", (int)s, what);
        exit(1);
    }
}

static void expect_error(fmi3Status s, const char *what)
{
    check(s, what);
    if (s != fmi3Error) {
        printf("%s: expected fmi3Error, got %d\n", what, (int)s);
        exit(1);
    }
}

static const char *token, *resources;
static unsigned n_variables, n_states;
static double reals[N_BUFFER];
static float floats[N_BUFFER];
static fmi3Boolean booleans[N_BUFFER];
static fmi3ValueReference vrs[4];
static fmi3Byte bytes[65536];

static fmi3Instance new_instance(int model_exchange)
{
    calls++;
    if (model_exchange)
        return fmi3InstantiateModelExchange("hostile", token, resources, fmi3False, fmi3False, NULL,
                                            logger);
    return fmi3InstantiateCoSimulation("hostile", token, resources, fmi3False, fmi3False, fmi3False,
                                       fmi3False, NULL, 0, NULL, logger, NULL);
}

/* Every function with a NULL instance: refused, no crash. */
static void null_instance(void)
{
    fmi3Boolean b = fmi3False;
    fmi3Float64 t = 0;
    size_t n = 0;
    fmi3FMUState state = NULL;
    expect_error(fmi3SetDebugLogging(NULL, fmi3True, 0, NULL), "SetDebugLogging(NULL)");
    expect_error(fmi3EnterInitializationMode(NULL, fmi3False, 0, 0, fmi3False, 0), "EnterInit(NULL)");
    expect_error(fmi3ExitInitializationMode(NULL), "ExitInit(NULL)");
    expect_error(fmi3Terminate(NULL), "Terminate(NULL)");
    expect_error(fmi3Reset(NULL), "Reset(NULL)");
    expect_error(fmi3GetFloat64(NULL, vrs, 1, reals, 1), "GetFloat64(NULL)");
    expect_error(fmi3SetFloat64(NULL, vrs, 1, reals, 1), "SetFloat64(NULL)");
    expect_error(fmi3GetFloat32(NULL, vrs, 1, floats, 1), "GetFloat32(NULL)");
    expect_error(fmi3SetFloat32(NULL, vrs, 1, floats, 1), "SetFloat32(NULL)");
    expect_error(fmi3GetBoolean(NULL, vrs, 1, booleans, 1), "GetBoolean(NULL)");
    expect_error(fmi3SetBoolean(NULL, vrs, 1, booleans, 1), "SetBoolean(NULL)");
    expect_error(fmi3DoStep(NULL, 0, 1e-3, fmi3False, &b, &b, &b, &t), "DoStep(NULL)");
    expect_error(fmi3GetFMUState(NULL, &state), "GetFMUState(NULL)");
    expect_error(fmi3SetFMUState(NULL, state), "SetFMUState(NULL)");
    expect_error(fmi3SerializedFMUStateSize(NULL, state, &n), "SerializedFMUStateSize(NULL)");
    expect_error(fmi3GetDirectionalDerivative(NULL, vrs, 1, vrs, 1, reals, 1, reals, 1), "DD(NULL)");
    expect_error(fmi3GetAdjointDerivative(NULL, vrs, 1, vrs, 1, reals, 1, reals, 1), "AD(NULL)");
    expect_error(fmi3EnterEventMode(NULL), "EnterEventMode(NULL)");
    expect_error(fmi3UpdateDiscreteStates(NULL, &b, &b, &b, &b, &b, &t), "UpdateDiscreteStates(NULL)");
    expect_error(fmi3EnterContinuousTimeMode(NULL), "EnterCT(NULL)");
    expect_error(fmi3SetTime(NULL, 0), "SetTime(NULL)");
    expect_error(fmi3GetContinuousStates(NULL, reals, n_states), "GetContinuousStates(NULL)");
    expect_error(fmi3GetNumberOfContinuousStates(NULL, &n), "GetNumberOfContinuousStates(NULL)");
    expect_error(fmi3GetIntervalDecimal(NULL, vrs, 1, reals, NULL), "GetIntervalDecimal(NULL)");
    expect_error(fmi3GetClock(NULL, vrs, 1, booleans), "GetClock(NULL)");
    expect_error(fmi3EnterStepMode(NULL), "EnterStepMode(NULL)");
    expect_error(fmi3GetInt32(NULL, vrs, 1, NULL, 1), "GetInt32(NULL)");
    fmi3FreeInstance(NULL);
}

/* Instantiations that must be refused (NULL), and NULL logger callbacks that must not crash. */
static void refused_instantiations(void)
{
    fmi3Instance c;
    fmi3ValueReference required[1] = {1};
    c = fmi3InstantiateCoSimulation("x", token, resources, fmi3False, fmi3False, fmi3True, fmi3False,
                                    NULL, 0, NULL, logger, NULL);
    calls++;
    if (c) { printf("eventModeUsed = true was accepted\n"); exit(1); }
    c = fmi3InstantiateCoSimulation("x", token, resources, fmi3False, fmi3False, fmi3False, fmi3False,
                                    required, 1, NULL, NULL, NULL);
    calls++;
    if (c) { printf("required intermediate variables were accepted\n"); exit(1); }
    c = fmi3InstantiateCoSimulation("x", "{not the token}", resources, fmi3False, fmi3False,
                                    fmi3False, fmi3False, NULL, 0, NULL, NULL, NULL);
    calls++;
    if (c) { printf("a wrong token was accepted\n"); exit(1); }
    c = fmi3InstantiateCoSimulation("", token, resources, fmi3False, fmi3False, fmi3False, fmi3False,
                                    NULL, 0, NULL, logger, NULL);
    calls++;
    if (c) { printf("an empty instance name was accepted\n"); exit(1); }
    c = fmi3InstantiateScheduledExecution("x", token, resources, fmi3False, fmi3False, NULL, logger,
                                          NULL, NULL, NULL);
    calls++;
    if (c) { printf("scheduled execution was accepted\n"); exit(1); }
    c = fmi3InstantiateModelExchange("x", token, resources, fmi3False, fmi3False, NULL, NULL);
    calls++;
    if ((c != NULL) != (n_states > 0)) { printf("Model Exchange: wrong answer\n"); exit(1); }
    if (c) fmi3FreeInstance(c);
}

static size_t random_vrs(void)
{
    size_t n = pick(4);
    for (size_t i = 0; i < n; i++) vrs[i] = pick(n_variables + 3);
    return n;
}

static size_t random_count(void)
{
    static const size_t counts[] = {0, 1, 3, 7, 9, 18, 25, 175, N_BUFFER / 2};
    return counts[pick(sizeof counts / sizeof counts[0])];
}

static void fill_values(void)
{
    for (size_t i = 0; i < N_BUFFER; i++) {
        reals[i] = value();
        floats[i] = (float)(pick(4) ? 0.5 * (double)pick(5) : 1e30);
        booleans[i] = pick(2) ? fmi3True : fmi3False;
    }
}

static void random_call(fmi3Instance c, fmi3FMUState *state)
{
    fmi3Boolean b1, b2, b3, b4, b5;
    fmi3Float64 t;
    size_t n, nvr;
    fmi3IntervalQualifier qualifiers[4];
    switch (pick(26)) {
    case 0: check(fmi3EnterInitializationMode(c, pick(2), value(), pick(3) ? 0.0 : value(), pick(2), value()), "EnterInit"); break;
    case 1: check(fmi3ExitInitializationMode(c), "ExitInit"); break;
    case 2: case 3: nvr = random_vrs(); check(fmi3SetFloat64(c, vrs, nvr, pick(8) ? reals : NULL, random_count()), "SetFloat64"); break;
    case 4: nvr = random_vrs(); check(fmi3GetFloat64(c, vrs, nvr, pick(8) ? reals : NULL, random_count()), "GetFloat64"); break;
    case 5: nvr = random_vrs(); check(fmi3SetFloat32(c, vrs, nvr, floats, random_count()), "SetFloat32"); break;
    case 6: nvr = random_vrs(); check(fmi3GetFloat32(c, vrs, nvr, floats, random_count()), "GetFloat32"); break;
    case 7: nvr = random_vrs(); check(pick(2) ? fmi3SetBoolean(c, vrs, nvr, booleans, random_count())
                                              : fmi3GetBoolean(c, vrs, nvr, booleans, random_count()), "Boolean"); break;
    case 8: case 9:
        check(fmi3DoStep(c, pick(3) ? 0.0 : value(), value(), fmi3False, &b1, &b2, &b3, &t), "DoStep");
        break;
    case 10: check(fmi3Terminate(c), "Terminate"); break;
    case 11: check(fmi3Reset(c), "Reset"); break;
    case 12: check(fmi3GetFMUState(c, state), "GetFMUState"); break;
    case 13: check(fmi3SetFMUState(c, pick(4) ? *state : NULL), "SetFMUState"); break;
    case 14:
        if (fmi3SerializedFMUStateSize(c, *state, &n) == fmi3OK && n <= sizeof bytes) {
            fmi3FMUState copy = NULL;
            check(fmi3SerializeFMUState(c, *state, bytes, n), "SerializeFMUState");
            if (pick(2)) bytes[pick((unsigned)n)] ^= 0x5a;          /* corrupted, at times */
            check(fmi3DeserializeFMUState(c, bytes, pick(4) ? n : n / 2, &copy), "DeserializeFMUState");
            if (copy) check(fmi3FreeFMUState(c, &copy), "FreeFMUState(copy)");
        }
        calls++;
        break;
    case 15: {
        size_t nu = random_vrs(), nk;
        fmi3ValueReference unknowns[4];
        memcpy(unknowns, vrs, sizeof vrs);
        nk = random_vrs();
        check(fmi3GetDirectionalDerivative(c, unknowns, nu, vrs, nk, reals, random_count(), reals + N_BUFFER / 2, random_count()), "DD");
        break;
    }
    case 16: {
        size_t nu = random_vrs(), nk;
        fmi3ValueReference unknowns[4];
        memcpy(unknowns, vrs, sizeof vrs);
        nk = random_vrs();
        check(fmi3GetAdjointDerivative(c, unknowns, nu, vrs, nk, reals, random_count(), reals + N_BUFFER / 2, random_count()), "AD");
        break;
    }
    case 17: check(fmi3EnterEventMode(c), "EnterEventMode"); break;
    case 18: check(fmi3UpdateDiscreteStates(c, &b1, &b2, &b3, &b4, &b5, &t), "UpdateDiscreteStates"); break;
    case 19: check(fmi3EnterContinuousTimeMode(c), "EnterCT"); break;
    case 20: check(fmi3SetTime(c, value()), "SetTime"); break;
    case 21: check(fmi3SetContinuousStates(c, reals, pick(3) ? n_states : n_states + 1), "SetContinuousStates"); break;
    case 22: check(pick(2) ? fmi3GetContinuousStateDerivatives(c, reals, n_states)
                           : fmi3GetEventIndicators(c, reals, pick(3) ? 2 : 5), "Derivatives/Indicators"); break;
    case 23: check(fmi3CompletedIntegratorStep(c, fmi3False, &b1, pick(8) ? &b2 : NULL), "CompletedIntegratorStep"); break;
    case 24: nvr = random_vrs(); check(fmi3GetIntervalDecimal(c, vrs, nvr, reals, qualifiers), "GetIntervalDecimal"); break;
    default: nvr = random_vrs(); check(pick(2) ? fmi3GetClock(c, vrs, nvr, booleans) : fmi3SetClock(c, vrs, nvr, booleans), "Clock"); break;
    }
}

int main(int argc, char **argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: fmi3_hostile_calls SEED CALLS TOKEN RESOURCE_PATH N_VARIABLES N_STATES [-v]\n");
        return 2;
    }
    rng_state = strtoull(argv[1], NULL, 10);
    long n_calls = strtol(argv[2], NULL, 10);
    token = argv[3];
    resources = argv[4];
    n_variables = (unsigned)strtoul(argv[5], NULL, 10);
    n_states = (unsigned)strtoul(argv[6], NULL, 10);
    quiet = !(argc > 7 && strcmp(argv[7], "-v") == 0);
    fill_values();
    null_instance();
    refused_instantiations();
    fmi3Instance slots[N_SLOTS] = {NULL};
    fmi3FMUState states[N_SLOTS] = {NULL};
    for (long k = 0; k < n_calls; k++) {
        unsigned s = pick(N_SLOTS);
        if (!slots[s] || pick(200) == 0) {
            if (slots[s]) fmi3FreeInstance(slots[s]);  /* its states go with it, freed or not */
            slots[s] = new_instance(n_states > 0 && pick(2));
            states[s] = NULL;
            if (!slots[s]) { printf("instantiation failed\n"); return 1; }
        }
        if (pick(50) == 0) fill_values();
        random_call(slots[s], &states[s]);
    }
    for (unsigned s = 0; s < N_SLOTS; s++)
        if (slots[s]) fmi3FreeInstance(slots[s]);
    printf("calls %ld ok %ld refused %ld\n", calls, ok, refused);
    return 0;
}
