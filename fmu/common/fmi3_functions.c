/* The FMI 3.0 API over the FMI 2.0 one (fmi2_functions.c, compiled into the same binary with
 * FMU_FMI2_INSIDE): co-simulation for all, Model Exchange for a model with continuous states.
 *
 * Every call maps onto the FMI 2.0 function that does the same, so both versions share one
 * state machine, one set of argument and value checks and one model: what this layer adds is
 * FMI 3.0's shape. A value reference names a whole variable (an array of `count` scalars, its
 * elements the FMI 2.0 layer's scalars first, first + 1, ...), Float32 variables are converted
 * to and from the doubles the model stores, time, the event indicators and a law's sample
 * clock are variables, and the adjoint derivative is the transposed forward one. A message of
 * the FMI 2.0 layer reaches the logger prefixed with the FMI 3.0 function that was called
 * ("fmi3SetFloat64: fmi2SetReal: ..."); an illegal call returns fmi3Error and moves the
 * instance to the error state, as in FMI 2.0.
 *
 * The FMU has no event mode in co-simulation (hasEventMode="false"): a law's sample clock is
 * ticked inside fmi3DoStep at each sample instant, as in FMI 2.0, and an importer that asks
 * for event mode is refused at instantiation (docs/platforms.md#fmi-3-clock). */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmu_model.h"

typedef enum {
    KIND_TIME,              /* the independent variable, value reference 0 */
    KIND_FLOAT64,
    KIND_FLOAT32,
    KIND_BOOLEAN,
    KIND_EVENT_INDICATORS,  /* Model Exchange: read through fmi2GetEventIndicators */
    KIND_CLOCK              /* a law's sample clock; first: the value reference of its period */
} Kind;

typedef struct {
    const char *name;
    Kind kind;
    unsigned first;
    unsigned count;
} Fmi3Variable;

#include "model_variables3.h"

/* Per instance: the importer's logger and environment, reached from the FMI 2.0 layer's
   callbacks (their componentEnvironment). */
typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
    const char *fn;                    /* the FMI 3.0 function being called */
    double buffer[FMI3_MAX_COUNT];     /* one variable's values, converted from or to Float32 */
} Environment;

static Environment *environment_of(ModelInstance *inst)
{
    return (Environment *)inst->cb.componentEnvironment;
}

/* The FMI 2.0 layer's logger: formats its message and hands it to the FMI 3.0 logger. */
static void forward_log(fmi2ComponentEnvironment component_environment, fmi2String instance_name,
                        fmi2Status status, fmi2String category, fmi2String message, ...)
{
    Environment *env = (Environment *)component_environment;
    char text[512], full[600];
    va_list args;
    (void)instance_name;
    if (!env || !env->log_message) return;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    if (env->fn && strncmp(text, "fmi2", 4) == 0) {
        snprintf(full, sizeof full, "%s: %s", env->fn, text);
        env->log_message(env->environment, (fmi3Status)status, category, full);
    } else {
        env->log_message(env->environment, (fmi3Status)status, category, text);
    }
}

#define ENTER(fn_name)                                            \
    ModelInstance *inst = (ModelInstance *)instance;              \
    const char *fn = fn_name;                                     \
    if (inst) environment_of(inst)->fn = fn

static fmi3Status refuse(ModelInstance *inst, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Log why, and move to the error state (any refused call does, as in FMI 2.0). */
static fmi3Status refuse(ModelInstance *inst, const char *fmt, ...)
{
    char text[512];
    va_list args;
    if (!inst) return fmi3Error;
    va_start(args, fmt);
    vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    log_error(inst, "%s", text);
    inst->state = STATE_ERROR;
    return fmi3Error;
}

static fmi3Status status3(fmi2Status s)
{
    return (fmi3Status)s;   /* fmi2OK .. fmi2Fatal are fmi3OK .. fmi3Fatal, in order */
}

static const char *kind_name(Kind kind)
{
    switch (kind) {
    case KIND_TIME:
    case KIND_FLOAT64:
    case KIND_EVENT_INDICATORS: return "Float64";
    case KIND_FLOAT32: return "Float32";
    case KIND_BOOLEAN: return "Boolean";
    case KIND_CLOCK: return "Clock";
    }
    return "unknown";
}

/* The variable of value reference vr if it is of one of the kinds (bits 1 << KIND_*), else
   NULL with the reason logged (and the instance in the error state). */
static const Fmi3Variable *variable_of(ModelInstance *inst, const char *fn, fmi3ValueReference vr,
                                       unsigned kinds, const char *type)
{
    if (vr >= N_FMI3_VARIABLES) {
        refuse(inst, "%s: value reference %u is not a variable of this FMU", fn, vr);
        return NULL;
    }
    const Fmi3Variable *v = &fmi3_variables[vr];
    if (!(kinds & (1u << v->kind))) {
        refuse(inst, "%s: value reference %u (%s) is a %s variable, not %s", fn, vr, v->name,
               kind_name(v->kind), type);
        return NULL;
    }
    return v;
}

/* 1 if every listed value reference is a variable of one of the kinds and their elements
   number n_expected; else 0 with the reason logged. */
static int elements_match(ModelInstance *inst, const char *fn, const char *argument,
                          const fmi3ValueReference vr[], size_t nvr, unsigned kinds,
                          const char *type, size_t n_expected, const char *count_argument)
{
    size_t total = 0;
    if (nvr > 0 && !vr) {
        refuse(inst, "%s: argument %s is NULL", fn, argument);
        return 0;
    }
    for (size_t i = 0; i < nvr; i++) {
        const Fmi3Variable *v = variable_of(inst, fn, vr[i], kinds, type);
        if (!v) return 0;
        total += v->count;
    }
    if (total != n_expected) {
        refuse(inst, "%s: %s = %llu, and the variables listed in %s have %llu elements", fn,
               count_argument, (unsigned long long)n_expected, argument,
               (unsigned long long)total);
        return 0;
    }
    return 1;
}

/* As elements_match, and the scalars of the listed variables, in order, into a new array
   (freed by the caller); 0 also when memory runs out. */
static int scalars_of(ModelInstance *inst, const char *fn, const char *argument,
                      const fmi3ValueReference vr[], size_t nvr, unsigned kinds, const char *type,
                      size_t n_expected, const char *count_argument, fmi2ValueReference **out)
{
    *out = NULL;
    if (!elements_match(inst, fn, argument, vr, nvr, kinds, type, n_expected, count_argument))
        return 0;
    *out = calloc(n_expected + 1, sizeof **out);
    if (!*out) {
        refuse(inst, "%s: out of memory", fn);
        return 0;
    }
    for (size_t i = 0, k = 0; i < nvr; i++)
        for (unsigned e = 0; e < fmi3_variables[vr[i]].count; e++)
            (*out)[k++] = fmi3_variables[vr[i]].first + e;
    return 1;
}

#define REAL_KINDS ((1u << KIND_FLOAT64) | (1u << KIND_FLOAT32))

/* The state check of an empty get or set, as the FMI 2.0 layer makes it for any list: an empty
   call is legal where a full one of that direction would be, and only there. */
#define EMPTY_GET(inst) status3(fmi2GetReal(inst, NULL, 0, NULL))
#define EMPTY_SET(inst) status3(fmi2SetReal(inst, NULL, 0, NULL))

/* ---- inquiry and logging ------------------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    ENTER("fmi3SetDebugLogging");
    (void)fn;
    return status3(fmi2SetDebugLogging(inst, loggingOn ? fmi2True : fmi2False, nCategories,
                                       categories));
}

/* ---- lifecycle ---------------------------------------------------------------------- */

static void log_before_instance(fmi3InstanceEnvironment environment, fmi3LogMessageCallback log,
                                const char *message)
{
    if (log) log(environment, fmi3Error, "logStatusError", message);
}

/* FMI 3.0 hands the resources folder as a path, FMI 2.0 as a file URI: the path,
   percent-encoded where a URI needs it. NULL for no path, or out of memory. */
static char *resource_uri(const char *path)
{
    if (!path) return NULL;
    size_t n = strlen(path);
    char *uri = malloc(8 + 3 * n + 1);
    if (!uri) return NULL;
    strcpy(uri, path[0] == '/' ? "file://" : "file:///");
    char *out = uri + strlen(uri);
    for (size_t i = 0; i < n; i++) {
        unsigned char ch = (unsigned char)path[i];
        if (ch == '\\') ch = '/';
        if ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
            strchr("-._~/:", ch))
            *out++ = (char)ch;
        else
            out += sprintf(out, "%%%02X", ch);
    }
    *out = '\0';
    return uri;
}

static fmi3Instance instantiate(const char *fn, fmi2Type type, fmi3String instanceName,
                                fmi3String instantiationToken, fmi3String resourcePath,
                                fmi3Boolean visible, fmi3Boolean loggingOn,
                                fmi3InstanceEnvironment instanceEnvironment,
                                fmi3LogMessageCallback logMessage)
{
    Environment *env = calloc(1, sizeof *env);
    char *uri = resource_uri(resourcePath);
    if (!env || (resourcePath && !uri)) {
        free(env);
        free(uri);
        log_before_instance(instanceEnvironment, logMessage, "out of memory");
        return NULL;
    }
    env->environment = instanceEnvironment;
    env->log_message = logMessage;
    env->fn = fn;
    const fmi2CallbackFunctions callbacks = {.logger = forward_log, .allocateMemory = calloc,
                                             .freeMemory = free, .stepFinished = NULL,
                                             .componentEnvironment = env};
    fmi2Component c = fmi2Instantiate(instanceName, type, instantiationToken, uri, &callbacks,
                                      visible ? fmi2True : fmi2False,
                                      loggingOn ? fmi2True : fmi2False);
    free(uri);
    if (!c) free(env);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    return instantiate("fmi3InstantiateModelExchange", fmi2ModelExchange, instanceName,
                       instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)earlyReturnAllowed;   /* a step never returns early: nothing to allow */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (eventModeUsed) {
        log_before_instance(instanceEnvironment, logMessage,
                            "fmi3InstantiateCoSimulation: eventModeUsed is true, and this FMU has "
                            "no event mode (hasEventMode=\"false\"): instantiate it with "
                            "eventModeUsed = false; a law samples its clock inside fmi3DoStep");
        return NULL;
    }
    if (nRequiredIntermediateVariables > 0) {
        log_before_instance(instanceEnvironment, logMessage,
                            "fmi3InstantiateCoSimulation: intermediate variables were required, "
                            "and this FMU provides no intermediate update");
        return NULL;
    }
    return instantiate("fmi3InstantiateCoSimulation", fmi2CoSimulation, instanceName,
                       instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
                       logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
    (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    log_before_instance(instanceEnvironment, logMessage,
                        "fmi3InstantiateScheduledExecution: this FMU has no scheduled-execution "
                        "interface (co-simulation, and Model Exchange for the plant)");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    ENTER("fmi3FreeInstance");
    (void)fn;
    if (!inst) return;
    Environment *env = environment_of(inst);
    int live = (inst->state & (STATES_CO_SIMULATION | STATES_MODEL_EXCHANGE)) != 0;
    fmi2FreeInstance(inst);
    if (live) free(env);   /* else the FMI 2.0 layer refused, and the instance is still there */
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    ENTER("fmi3EnterInitializationMode");
    (void)fn;
    fmi2Status s = fmi2SetupExperiment(inst, toleranceDefined ? fmi2True : fmi2False, tolerance,
                                       startTime, stopTimeDefined ? fmi2True : fmi2False, stopTime);
    if (s > fmi2Warning) return status3(s);
    return status3(fmi2EnterInitializationMode(inst));
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    ENTER("fmi3ExitInitializationMode");
    (void)fn;
    return status3(fmi2ExitInitializationMode(inst));
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    ENTER("fmi3Terminate");
    (void)fn;
    return status3(fmi2Terminate(inst));
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    ENTER("fmi3Reset");
    (void)fn;
    return status3(fmi2Reset(inst));
}

/* ---- get and set -------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    ENTER("fmi3GetFloat64");
    unsigned kinds = (1u << KIND_TIME) | (1u << KIND_FLOAT64) | (1u << KIND_EVENT_INDICATORS);
    if (!inst) return fmi3Error;
    if (!elements_match(inst, fn, "valueReferences", valueReferences, nValueReferences, kinds,
                        "Float64", nValues, "nValues"))
        return fmi3Error;
    if (nValues > 0 && !values) return refuse(inst, "%s: argument values is NULL", fn);
    if (nValueReferences == 0) return EMPTY_GET(inst);
    fmi2Status status = fmi2OK;
    for (size_t i = 0, k = 0; i < nValueReferences && status <= fmi2Warning; i++) {
        const Fmi3Variable *v = &fmi3_variables[valueReferences[i]];
        fmi2Status s;
        if (v->kind == KIND_TIME) {
            s = fmi2GetReal(inst, NULL, 0, NULL);   /* the state check, for time as for any variable */
            if (s <= fmi2Warning) values[k] = inst->time;
        } else if (v->kind == KIND_EVENT_INDICATORS)
            s = fmi2GetEventIndicators(inst, &values[k], v->count);
        else
            s = fmi2GetReal(inst, &scalar_vrs[v->first], v->count, &values[k]);
        if (s > status) status = s;
        k += v->count;
    }
    return status3(status);
}

fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float32 values[], size_t nValues)
{
    ENTER("fmi3GetFloat32");
    if (!inst) return fmi3Error;
    if (!elements_match(inst, fn, "valueReferences", valueReferences, nValueReferences,
                        1u << KIND_FLOAT32, "Float32", nValues, "nValues"))
        return fmi3Error;
    if (nValues > 0 && !values) return refuse(inst, "%s: argument values is NULL", fn);
    if (nValueReferences == 0) return EMPTY_GET(inst);
    double *buffer = environment_of(inst)->buffer;
    fmi2Status status = fmi2OK;
    for (size_t i = 0, k = 0; i < nValueReferences && status <= fmi2Warning; i++) {
        const Fmi3Variable *v = &fmi3_variables[valueReferences[i]];
        fmi2Status s = fmi2GetReal(inst, &scalar_vrs[v->first], v->count, buffer);
        /* Beyond FLT_MAX, C leaves (float)x undefined (x86 gives inf, as OK): such a value
           (a law's command gone astray) is refused, the element named, none of it written. */
        for (unsigned e = 0; s <= fmi2Warning && e < v->count; e++)
            if (isfinite(buffer[e]) && fabs(buffer[e]) > FLT_MAX)
                return refuse(inst, "%s: %s[%u] = %g is beyond Float32's range (+-%g)", fn, v->name,
                              e + 1, buffer[e], (double)FLT_MAX);
        if (s <= fmi2Warning)
            for (unsigned e = 0; e < v->count; e++) values[k + e] = (float)buffer[e];
        if (s > status) status = s;
        k += v->count;
    }
    return status3(status);
}

/* fmi3SetFloat64 and fmi3SetFloat32: one fmi2SetReal over every element, so that a refused
   value leaves every variable as it was. */
static fmi3Status set_reals(ModelInstance *inst, const char *fn, Kind kind,
                            const fmi3ValueReference vr[], size_t nvr, const double *doubles,
                            const float *floats, size_t n_values)
{
    fmi2ValueReference *scalars;
    if (!inst) return fmi3Error;
    if (!scalars_of(inst, fn, "valueReferences", vr, nvr, 1u << kind, kind_name(kind), n_values,
                    "nValues", &scalars))
        return fmi3Error;
    if (n_values > 0 && !doubles && !floats) {
        free(scalars);
        return refuse(inst, "%s: argument values is NULL", fn);
    }
    double *values = floats ? calloc(n_values + 1, sizeof *values) : NULL;
    if (floats && !values) {
        free(scalars);
        return refuse(inst, "%s: out of memory", fn);
    }
    for (size_t i = 0; floats && i < n_values; i++) values[i] = floats[i];
    fmi2Status s = fmi2SetReal(inst, scalars, n_values, floats ? values : doubles);
    free(values);
    free(scalars);
    return status3(s);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    ENTER("fmi3SetFloat64");
    return set_reals(inst, fn, KIND_FLOAT64, valueReferences, nValueReferences, values, NULL,
                     nValues);
}

fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float32 values[], size_t nValues)
{
    ENTER("fmi3SetFloat32");
    return set_reals(inst, fn, KIND_FLOAT32, valueReferences, nValueReferences, NULL, values,
                     nValues);
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Boolean values[], size_t nValues)
{
    ENTER("fmi3GetBoolean");
    fmi2ValueReference *scalars;
    if (!inst) return fmi3Error;
    if (!scalars_of(inst, fn, "valueReferences", valueReferences, nValueReferences,
                    1u << KIND_BOOLEAN, "Boolean", nValues, "nValues", &scalars))
        return fmi3Error;
    if (nValues > 0 && !values) {
        free(scalars);
        return refuse(inst, "%s: argument values is NULL", fn);
    }
    fmi2Boolean *b = calloc(nValues + 1, sizeof *b);
    fmi2Status s = b ? fmi2GetBoolean(inst, scalars, nValues, b) : fmi2Error;
    for (size_t i = 0; b && s <= fmi2Warning && i < nValues; i++) values[i] = b[i] != fmi2False;
    free(scalars);
    free(b);
    return b ? status3(s) : refuse(inst, "%s: out of memory", fn);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Boolean values[], size_t nValues)
{
    ENTER("fmi3SetBoolean");
    fmi2ValueReference *scalars;
    if (!inst) return fmi3Error;
    if (!scalars_of(inst, fn, "valueReferences", valueReferences, nValueReferences,
                    1u << KIND_BOOLEAN, "Boolean", nValues, "nValues", &scalars))
        return fmi3Error;
    if (nValues > 0 && !values) {
        free(scalars);
        return refuse(inst, "%s: argument values is NULL", fn);
    }
    fmi2Boolean *b = calloc(nValues + 1, sizeof *b);
    for (size_t i = 0; b && i < nValues; i++) b[i] = values[i] ? fmi2True : fmi2False;
    fmi2Status s = b ? fmi2SetBoolean(inst, scalars, nValues, b) : fmi2Error;
    free(scalars);
    free(b);
    return b ? status3(s) : refuse(inst, "%s: out of memory", fn);
}

/* The types this FMU has no variable of: an empty list is answered (in a state that allows
   it), any value reference refused. */
#define NO_VARIABLE_OF(function, type, value_type, qualifier, empty)                           \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference valueReferences[],     \
                        size_t nValueReferences, qualifier value_type values[], size_t nValues) \
    {                                                                                         \
        ENTER(#function);                                                                     \
        (void)values; (void)nValues;                                                          \
        if (!inst) return fmi3Error;                                                          \
        if (nValueReferences == 0) return empty(inst);                                        \
        if (!valueReferences) return refuse(inst, "%s: argument valueReferences is NULL", fn); \
        return refuse(inst, "%s: value reference %u: this FMU has no %s variable", fn,        \
                      valueReferences[0], type);                                              \
    }

NO_VARIABLE_OF(fmi3GetInt8, "Int8", fmi3Int8, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetUInt8, "UInt8", fmi3UInt8, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetInt16, "Int16", fmi3Int16, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetUInt16, "UInt16", fmi3UInt16, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetInt32, "Int32", fmi3Int32, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetUInt32, "UInt32", fmi3UInt32, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetInt64, "Int64", fmi3Int64, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetUInt64, "UInt64", fmi3UInt64, , EMPTY_GET)
NO_VARIABLE_OF(fmi3GetString, "String", fmi3String, , EMPTY_GET)
NO_VARIABLE_OF(fmi3SetInt8, "Int8", fmi3Int8, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetUInt8, "UInt8", fmi3UInt8, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetInt16, "Int16", fmi3Int16, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetUInt16, "UInt16", fmi3UInt16, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetInt32, "Int32", fmi3Int32, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetUInt32, "UInt32", fmi3UInt32, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetInt64, "Int64", fmi3Int64, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetUInt64, "UInt64", fmi3UInt64, const, EMPTY_SET)
NO_VARIABLE_OF(fmi3SetString, "String", fmi3String, const, EMPTY_SET)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, size_t valueSizes[], fmi3Binary values[],
                         size_t nValues)
{
    ENTER("fmi3GetBinary");
    (void)valueSizes; (void)values; (void)nValues;
    if (!inst) return fmi3Error;
    if (nValueReferences == 0) return EMPTY_GET(inst);
    if (!valueReferences) return refuse(inst, "%s: argument valueReferences is NULL", fn);
    return refuse(inst, "%s: value reference %u: this FMU has no Binary variable", fn,
                  valueReferences[0]);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                         size_t nValueReferences, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    ENTER("fmi3SetBinary");
    (void)valueSizes; (void)values; (void)nValues;
    if (!inst) return fmi3Error;
    if (nValueReferences == 0) return EMPTY_SET(inst);
    if (!valueReferences) return refuse(inst, "%s: argument valueReferences is NULL", fn);
    return refuse(inst, "%s: value reference %u: this FMU has no Binary variable", fn,
                  valueReferences[0]);
}

/* ---- clocks ------------------------------------------------------------------------- */

/* Without event mode the importer neither reads nor activates a clock: the law's is ticked
   inside fmi3DoStep. Its interval, Ts, may be read. */
static fmi3Status clock_is_internal(ModelInstance *inst, const char *fn, size_t n)
{
    if (!inst) return fmi3Error;
    if (n == 0) return fmi3OK;
    return refuse(inst, "%s: this FMU has no event mode (hasEventMode=\"false\"): a law's sample "
                        "clock ticks inside fmi3DoStep, at every Ts", fn);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, fmi3Clock values[])
{
    ENTER("fmi3GetClock");
    (void)valueReferences; (void)values;
    return clock_is_internal(inst, fn, nValueReferences);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                        size_t nValueReferences, const fmi3Clock values[])
{
    ENTER("fmi3SetClock");
    (void)valueReferences; (void)values;
    return clock_is_internal(inst, fn, nValueReferences);
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    ENTER("fmi3GetIntervalDecimal");
    if (!inst) return fmi3Error;
    if (inst->state & (STATE_START | STATE_INSTANTIATED))   /* for an empty list too */
        return refuse(inst, "%s: the interval is known from initialization mode on (Ts may "
                            "still be set before)", fn);
    if (nValueReferences == 0) return fmi3OK;
    if (!valueReferences || !intervals || !qualifiers)
        return refuse(inst, "%s: argument valueReferences, intervals or qualifiers is NULL", fn);
    for (size_t i = 0; i < nValueReferences; i++)
        if (!variable_of(inst, fn, valueReferences[i], 1u << KIND_CLOCK, "Clock"))
            return fmi3Error;
    for (size_t i = 0; i < nValueReferences; i++) {
        intervals[i] = inst->r[fmi3_variables[valueReferences[i]].first];
        qualifiers[i] = fmi3IntervalChanged;
    }
    return fmi3OK;
}

#if defined(__GNUC__)
#define UNUSED __attribute__((unused))
#else
#define UNUSED
#endif

/* A function this FMU does not provide: logs why, and refuses. */
#define NOT_PROVIDED(function, why, ...)                                              \
    fmi3Status function(fmi3Instance instance, __VA_ARGS__)                           \
    {                                                                                 \
        ENTER(#function);                                                             \
        if (!inst) return fmi3Error;                                                  \
        return refuse(inst, "%s: not provided (%s)", fn, why);                        \
    }

NOT_PROVIDED(fmi3GetIntervalFraction, "supportsFraction is false",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED fmi3UInt64 counters[], UNUSED fmi3UInt64 resolutions[], UNUSED fmi3IntervalQualifier qualifiers[])
NOT_PROVIDED(fmi3GetShiftDecimal, "the clock has no shift",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED fmi3Float64 shifts[])
NOT_PROVIDED(fmi3GetShiftFraction, "the clock has no shift",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED fmi3UInt64 counters[], UNUSED fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetIntervalDecimal, "the interval is Ts, a parameter, not set by the importer",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED const fmi3Float64 intervals[])
NOT_PROVIDED(fmi3SetIntervalFraction, "supportsFraction is false",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED const fmi3UInt64 counters[], UNUSED const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3SetShiftDecimal, "the clock has no shift",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED const fmi3Float64 shifts[])
NOT_PROVIDED(fmi3SetShiftFraction, "the clock has no shift",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED const fmi3UInt64 counters[], UNUSED const fmi3UInt64 resolutions[])
NOT_PROVIDED(fmi3GetNumberOfVariableDependencies, "providesPerElementDependencies is false",
             UNUSED fmi3ValueReference valueReference, UNUSED size_t *nDependencies)
NOT_PROVIDED(fmi3GetVariableDependencies, "providesPerElementDependencies is false",
             UNUSED fmi3ValueReference dependent, UNUSED size_t elementIndicesOfDependent[],
             UNUSED fmi3ValueReference independents[], UNUSED size_t elementIndicesOfIndependents[],
             UNUSED fmi3DependencyKind dependencyKinds[], UNUSED size_t nDependencies)
NOT_PROVIDED(fmi3GetOutputDerivatives, "maxOutputDerivativeOrder is 0",
             UNUSED const fmi3ValueReference valueReferences[], UNUSED size_t nValueReferences,
             UNUSED const fmi3Int32 orders[], UNUSED fmi3Float64 values[], UNUSED size_t nValues)

#define NOT_PROVIDED_0(function, why)                                                 \
    fmi3Status function(fmi3Instance instance)                                        \
    {                                                                                 \
        ENTER(#function);                                                             \
        if (!inst) return fmi3Error;                                                  \
        return refuse(inst, "%s: not provided (%s)", fn, why);                        \
    }

NOT_PROVIDED_0(fmi3EnterConfigurationMode, "the FMU has no structural parameter")
NOT_PROVIDED_0(fmi3ExitConfigurationMode, "the FMU has no structural parameter")
NOT_PROVIDED_0(fmi3EvaluateDiscreteStates, "providesEvaluateDiscreteStates is false")
NOT_PROVIDED_0(fmi3EnterStepMode, "co-simulation has no event mode to leave: hasEventMode is false")

/* ---- FMU state ---------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER("fmi3GetFMUState");
    (void)fn;
    return status3(fmi2GetFMUstate(inst, FMUState));
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    ENTER("fmi3SetFMUState");
    (void)fn;
    return status3(fmi2SetFMUstate(inst, FMUState));
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    ENTER("fmi3FreeFMUState");
    (void)fn;
    return status3(fmi2FreeFMUstate(inst, FMUState));
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    ENTER("fmi3SerializedFMUStateSize");
    (void)fn;
    return status3(fmi2SerializedFMUstateSize(inst, FMUState, size));
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    ENTER("fmi3SerializeFMUState");
    (void)fn;
    return status3(fmi2SerializeFMUstate(inst, FMUState, (fmi2Byte *)serializedState, size));
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    ENTER("fmi3DeserializeFMUState");
    (void)fn;
    return status3(fmi2DeSerializeFMUstate(inst, (const fmi2Byte *)serializedState, size,
                                           FMUState));
}

/* ---- partial derivatives ------------------------------------------------------------ */

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                        size_t nUnknowns, const fmi3ValueReference knowns[],
                                        size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    ENTER("fmi3GetDirectionalDerivative");
    fmi2ValueReference *u, *k;
    if (!inst) return fmi3Error;
    if (!scalars_of(inst, fn, "unknowns", unknowns, nUnknowns, REAL_KINDS, "a Float64 or Float32",
                    nSensitivity, "nSensitivity", &u))
        return fmi3Error;
    if (!scalars_of(inst, fn, "knowns", knowns, nKnowns, REAL_KINDS, "a Float64 or Float32", nSeed,
                    "nSeed", &k)) {
        free(u);
        return fmi3Error;
    }
    fmi2Status s = fmi2GetDirectionalDerivative(inst, u, nSensitivity, k, nSeed, seed, sensitivity);
    free(u);
    free(k);
    return status3(s);
}

/* sensitivity[j] = sum over i of seed[i] d unknown[i] / d known[j]: the Jacobian's transpose
   times the seed, its columns from the forward derivative (one known at a time), so that the
   two derivatives are of the same generated function. */
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[],
                                    size_t nUnknowns, const fmi3ValueReference knowns[],
                                    size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    ENTER("fmi3GetAdjointDerivative");
    fmi2ValueReference *u, *k;
    if (!inst) return fmi3Error;
    if (!scalars_of(inst, fn, "unknowns", unknowns, nUnknowns, REAL_KINDS, "a Float64 or Float32",
                    nSeed, "nSeed", &u))
        return fmi3Error;
    if (!scalars_of(inst, fn, "knowns", knowns, nKnowns, REAL_KINDS, "a Float64 or Float32",
                    nSensitivity, "nSensitivity", &k)) {
        free(u);
        return fmi3Error;
    }
    /* The state and whether this interface provides the derivative, checked by the FMI 2.0
       layer once, before any column: an empty call is refused where a full one would be. */
    fmi3Status status = status3(fmi2GetDirectionalDerivative(inst, NULL, 0, NULL, 0, NULL, NULL));
    if (status > fmi3Warning) {
        free(u);
        free(k);
        return status;
    }
    double *column = calloc(nSeed + 1, sizeof *column);
    if ((nSeed > 0 && !seed) || (nSensitivity > 0 && !sensitivity))
        status = refuse(inst, "%s: argument seed or sensitivity is NULL", fn);
    else if (!column)
        status = refuse(inst, "%s: out of memory", fn);
    for (size_t i = 0; status == fmi3OK && i < nSeed; i++)
        if (!isfinite(seed[i]))
            status = refuse(inst, "%s: seed[%llu] = %g is not a finite number", fn,
                            (unsigned long long)i, seed[i]);
    for (size_t j = 0; status <= fmi3Warning && j < nSensitivity; j++) {
        const double one = 1.0;
        fmi3Status s = status3(fmi2GetDirectionalDerivative(inst, u, nSeed, &k[j], 1, &one, column));
        if (s > status) status = s;
        if (s > fmi3Warning) break;
        double sum = 0;
        for (size_t i = 0; i < nSeed; i++) sum += seed[i] * column[i];
        sensitivity[j] = sum;
    }
    free(column);
    free(u);
    free(k);
    return status;
}

/* ---- co-simulation ------------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    ENTER("fmi3DoStep");
    if (!inst) return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return refuse(inst, "%s: argument eventHandlingNeeded, terminateSimulation, earlyReturn "
                            "or lastSuccessfulTime is NULL", fn);
    fmi2Status s = fmi2DoStep(inst, currentCommunicationPoint, communicationStepSize,
                              noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    *eventHandlingNeeded = fmi3False;
    *earlyReturn = fmi3False;
    *terminateSimulation = inst->terminated_by_model ? fmi3True : fmi3False;
    *lastSuccessfulTime = inst->time;
    return status3(s);
}

/* ---- Model Exchange ----------------------------------------------------------------- */

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    ENTER("fmi3EnterEventMode");
    (void)fn;
    return status3(fmi2EnterEventMode(inst));
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    ENTER("fmi3UpdateDiscreteStates");
    if (!inst) return fmi3Error;
    if (!discreteStatesNeedUpdate || !terminateSimulation || !nominalsOfContinuousStatesChanged ||
        !valuesOfContinuousStatesChanged || !nextEventTimeDefined || !nextEventTime)
        return refuse(inst, "%s: an output argument is NULL", fn);
    fmi2EventInfo info;
    fmi2Status s = fmi2NewDiscreteStates(inst, &info);
    if (s > fmi2Warning) return status3(s);
    *discreteStatesNeedUpdate = info.newDiscreteStatesNeeded != fmi2False;
    *terminateSimulation = info.terminateSimulation != fmi2False;
    *nominalsOfContinuousStatesChanged = info.nominalsOfContinuousStatesChanged != fmi2False;
    *valuesOfContinuousStatesChanged = info.valuesOfContinuousStatesChanged != fmi2False;
    *nextEventTimeDefined = info.nextEventTimeDefined != fmi2False;
    *nextEventTime = info.nextEventTime;
    return status3(s);
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    ENTER("fmi3EnterContinuousTimeMode");
    (void)fn;
    return status3(fmi2EnterContinuousTimeMode(inst));
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    ENTER("fmi3CompletedIntegratorStep");
    fmi2Boolean enter = fmi2False, terminate = fmi2False;
    if (!inst) return fmi3Error;
    if (!enterEventMode || !terminateSimulation)
        return refuse(inst, "%s: argument enterEventMode or terminateSimulation is NULL", fn);
    fmi2Status s = fmi2CompletedIntegratorStep(inst, noSetFMUStatePriorToCurrentPoint ? fmi2True
                                                                                      : fmi2False,
                                               &enter, &terminate);
    *enterEventMode = enter != fmi2False;
    *terminateSimulation = terminate != fmi2False;
    return status3(s);
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    ENTER("fmi3SetTime");
    (void)fn;
    return status3(fmi2SetTime(inst, time));
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER("fmi3SetContinuousStates");
    (void)fn;
    return status3(fmi2SetContinuousStates(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    ENTER("fmi3GetContinuousStateDerivatives");
    (void)fn;
    return status3(fmi2GetDerivatives(inst, derivatives, nContinuousStates));
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[],
                                  size_t nEventIndicators)
{
    ENTER("fmi3GetEventIndicators");
    (void)fn;
    return status3(fmi2GetEventIndicators(inst, eventIndicators, nEventIndicators));
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    ENTER("fmi3GetContinuousStates");
    (void)fn;
    return status3(fmi2GetContinuousStates(inst, continuousStates, nContinuousStates));
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[],
                                             size_t nContinuousStates)
{
    ENTER("fmi3GetNominalsOfContinuousStates");
    (void)fn;
    return status3(fmi2GetNominalsOfContinuousStates(inst, nominals, nContinuousStates));
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    ENTER("fmi3GetNumberOfEventIndicators");
    if (!inst) return fmi3Error;
    if (!nEventIndicators) return refuse(inst, "%s: argument nEventIndicators is NULL", fn);
    *nEventIndicators = model_info.n_event_indicators;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    ENTER("fmi3GetNumberOfContinuousStates");
    if (!inst) return fmi3Error;
    if (!nContinuousStates) return refuse(inst, "%s: argument nContinuousStates is NULL", fn);
    *nContinuousStates = model_info.n_states;
    return fmi3OK;
}

/* ---- scheduled execution ------------------------------------------------------------ */

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    ENTER("fmi3ActivateModelPartition");
    (void)clockReference; (void)activationTime;
    if (!inst) return fmi3Error;
    return refuse(inst, "%s: this FMU has no scheduled-execution interface", fn);
}
