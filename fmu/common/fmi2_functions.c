/* The FMI 2.0 API, shared by every FMU of the project: co-simulation for all, Model Exchange
 * for a model with continuous states (ModelInfo.n_states > 0).
 *
 * The state machine is a table: each function names the states in which it may be
 * called (and, if it belongs to one interface, that interface), and one check at its top
 * logs and refuses an illegal call. Any fmi2Error moves the instance to the error state,
 * from which only fmi2SetFMUstate, fmi2Reset, getters and fmi2FreeInstance lead on (FMI 2.0,
 * sections 2.1.3, 3.2.3 and 4.2.4). */
#include <math.h>
#include <string.h>

#include "fmu_model.h"
#include "fmu_state.h"

#define ALL_BUT_START (STATES_CO_SIMULATION | STATES_MODEL_EXCHANGE)
/* After initialization: stepping (co-simulation), or in event or continuous-time mode. */
#define INITIALIZED (STATE_STEP_COMPLETE | STATE_EVENT_MODE | STATE_CONTINUOUS_TIME)
#define MASK_GET (STATE_INITIALIZATION | STATE_STEP_COMPLETE | STATE_STEP_FAILED | \
                  STATE_EVENT_MODE | STATE_CONTINUOUS_TIME | STATE_TERMINATED | STATE_ERROR)
#define MASK_SET (STATE_INSTANTIATED | STATE_INITIALIZATION | INITIALIZED)
#define MASK_STATUS (STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_TERMINATED)
/* Model Exchange (FMI 2.0, 3.2.3): what may be read once initialization has begun. */
#define MASK_ME_GET (STATE_INITIALIZATION | STATE_EVENT_MODE | STATE_CONTINUOUS_TIME | \
                     STATE_TERMINATED | STATE_ERROR)

static const char *state_name(InstanceState s)
{
    switch (s) {
    case STATE_START: return "start";
    case STATE_INSTANTIATED: return "instantiated";
    case STATE_INITIALIZATION: return "initialization mode";
    case STATE_STEP_COMPLETE: return "step complete";
    case STATE_STEP_FAILED: return "step failed";
    case STATE_TERMINATED: return "terminated";
    case STATE_ERROR: return "error";
    case STATE_EVENT_MODE: return "event mode";
    case STATE_CONTINUOUS_TIME: return "continuous-time mode";
    }
    return "unknown";
}

static fmi2Status finish(ModelInstance *inst, fmi2Status status)
{
    if (status == fmi2Error || status == fmi2Fatal) inst->state = STATE_ERROR;
    return status;
}

static int allowed(ModelInstance *inst, const char *fn, int mask)
{
    if (!inst) return 0;
    if (inst->state & mask) return 1;
    log_error(inst, "%s: illegal call sequence in state '%s'", fn, state_name(inst->state));
    inst->state = STATE_ERROR;
    return 0;
}

/* The functions of one interface are refused, with the reason, on an instance of the other. */
static int of_interface(ModelInstance *inst, const char *fn, fmi2Type type)
{
    if (!inst || inst->type == type) return 1;
    log_error(inst, "%s: a %s function, and this instance is %s", fn,
              type == fmi2ModelExchange ? "Model Exchange" : "co-simulation",
              inst->type == fmi2ModelExchange ? "Model Exchange" : "co-simulation");
    inst->state = STATE_ERROR;
    return 0;
}

#define BEGIN(fn_name, mask)                                      \
    ModelInstance *inst = (ModelInstance *)c;                     \
    const char *fn = fn_name;                                     \
    (void)fn;                                                     \
    if (!allowed(inst, fn, (mask))) return fmi2Error

/* BEGIN for a function of one interface only: that is checked first, the better reason. */
#define BEGIN_OF(fn_name, mask, type)                             \
    ModelInstance *inst = (ModelInstance *)c;                     \
    const char *fn = fn_name;                                     \
    if (!inst || !of_interface(inst, fn, (type)) || !allowed(inst, fn, (mask))) return fmi2Error

/* The values changed: outputs and derivatives are recomputed when next read. */
static void values_changed(ModelInstance *inst)
{
    inst->outputs_dirty = 1;
    inst->derivatives_dirty = 1;
}

#define ASSERT_NOT_NULL(p)                                        \
    do {                                                          \
        if (!(p)) {                                               \
            log_error(inst, "%s: argument %s is NULL", fn, #p);   \
            return finish(inst, fmi2Error);                       \
        }                                                         \
    } while (0)

#define ASSERT_ARRAY(vr, nvr, values)                             \
    do {                                                          \
        if ((nvr) > 0) {                                          \
            ASSERT_NOT_NULL(vr);                                  \
            ASSERT_NOT_NULL(values);                              \
        }                                                         \
    } while (0)

/* ---- inquiry ---------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    BEGIN("fmi2SetDebugLogging", ALL_BUT_START);
    if (nCategories > 0) ASSERT_NOT_NULL(categories);
    return finish(inst, log_categories_set(inst, loggingOn, nCategories, categories));
}

/* ---- lifecycle -------------------------------------------------------------------- */

static void set_start_values(ModelInstance *inst)
{
    for (size_t i = 0; i < model_info.n_real; i++) inst->r[i] = model_info.reals[i].start;
    for (size_t i = 0; i < model_info.n_boolean; i++) inst->b[i] = model_info.booleans[i].start;
    if (model_info.n_internal) memset(inst->internal, 0, model_info.n_internal * sizeof(double));
    inst->start_time = 0;
    inst->time = 0;
    inst->last_step = INFINITY;
    values_changed(inst);
    inst->terminated_by_model = 0;
    inst->state = STATE_INSTANTIATED;
}

static void free_instance(ModelInstance *inst)
{
    fmi2CallbackFreeMemory free_memory = inst->cb.freeMemory;
    if (model_info.free_resources && inst->model_data) model_info.free_resources(inst);
    fmu_state_free_all(inst);
    free_memory(inst->name);
    free_memory(inst->r);
    free_memory(inst->b);
    free_memory(inst->internal);
    free_memory(inst->scratch);
    free_memory(inst);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    (void)visible;
    if (!functions || !functions->allocateMemory || !functions->freeMemory) return NULL;
    const char *name = instanceName ? instanceName : "";
    const char *why = NULL;
    if (!instanceName || !instanceName[0]) why = "instanceName is empty";
    else if (fmuType == fmi2ModelExchange && model_info.n_states == 0)
        why = "fmuType is fmi2ModelExchange, and this FMU is co-simulation only";
    else if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange)
        why = "fmuType is neither fmi2ModelExchange nor fmi2CoSimulation";
    else if (!fmuGUID || strcmp(fmuGUID, model_info.guid) != 0) why = "fmuGUID does not match";
    if (why) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: %s (this is %s, GUID %s)", why,
                              model_info.identifier, model_info.guid);
        return NULL;
    }
    ModelInstance *inst = functions->allocateMemory(1, sizeof(ModelInstance));
    if (!inst) return NULL;
    inst->cb = *functions;
    inst->type = fmuType;
    inst->log_categories = loggingOn ? LOG_ALL_CATEGORIES : 0;
    size_t name_len = strlen(instanceName) + 1;
    inst->name = functions->allocateMemory(name_len, 1);
    /* +1: a model may have no variables of a type, and calloc(0) may return NULL. */
    inst->r = functions->allocateMemory(model_info.n_real + 1, sizeof(double));
    inst->b = functions->allocateMemory(model_info.n_boolean + 1, sizeof(int));
    inst->internal = functions->allocateMemory(model_info.n_internal + 1, sizeof(double));
    inst->scratch = functions->allocateMemory(model_info.scratch_bytes + 1, 1);
    if (!inst->name || !inst->r || !inst->b || !inst->internal || !inst->scratch) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error,
                              "logStatusError", "fmi2Instantiate: out of memory");
        free_instance(inst);
        return NULL;
    }
    memcpy(inst->name, instanceName, name_len);
    if (model_info.load_resources &&
        model_info.load_resources(inst, fmuResourceLocation) > fmi2Warning) {
        free_instance(inst);
        return NULL;
    }
    set_start_values(inst);
    log_event(inst, "fmi2Instantiate: %s instantiated for %s", model_info.identifier,
              fmuType == fmi2ModelExchange ? "Model Exchange" : "co-simulation");
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    ModelInstance *inst = (ModelInstance *)c;
    if (!inst || !allowed(inst, "fmi2FreeInstance", ALL_BUT_START)) return;
    free_instance(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    BEGIN("fmi2SetupExperiment", STATE_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) {
        log_error(inst, "fmi2SetupExperiment: startTime = %g is not finite", startTime);
        return finish(inst, fmi2Error);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        log_error(inst, "fmi2SetupExperiment: stopTime = %g is before startTime = %g", stopTime,
                  startTime);
        return finish(inst, fmi2Error);
    }
    inst->start_time = startTime;
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    BEGIN("fmi2EnterInitializationMode", STATE_INSTANTIATED);
    inst->state = STATE_INITIALIZATION;
    values_changed(inst);
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    BEGIN("fmi2ExitInitializationMode", STATE_INITIALIZATION);
    fmi2Status status = model_info.initialize(inst);
    if (status > fmi2Warning) return finish(inst, status);
    /* Model Exchange goes on in event mode, where the importer iterates fmi2NewDiscreteStates. */
    inst->state = inst->type == fmi2ModelExchange ? STATE_EVENT_MODE : STATE_STEP_COMPLETE;
    values_changed(inst);
    return status;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    BEGIN("fmi2Terminate", STATE_STEP_COMPLETE | STATE_STEP_FAILED | STATE_EVENT_MODE |
                               STATE_CONTINUOUS_TIME);
    inst->state = STATE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    BEGIN("fmi2Reset", ALL_BUT_START);
    set_start_values(inst);
    return fmi2OK;
}

/* ---- get and set ------------------------------------------------------------------ */

static fmi2Status refresh_outputs(ModelInstance *inst)
{
    if (!inst->outputs_dirty || inst->state == STATE_ERROR) return fmi2OK;
    fmi2Status status = model_info.update_outputs(inst);
    if (status <= fmi2Warning) inst->outputs_dirty = 0;
    return status;
}

/* Bring the derivative variables up to date (after the outputs: initialization sets the state). */
static fmi2Status refresh_derivatives(ModelInstance *inst)
{
    fmi2Status status = refresh_outputs(inst);
    if (status > fmi2Warning || !inst->derivatives_dirty || inst->state == STATE_ERROR) return status;
    fmi2Status computed = model_info.derivatives(inst);
    if (computed <= fmi2Warning) inst->derivatives_dirty = 0;
    return computed > status ? computed : status;
}

static int is_state(fmi2ValueReference vr)
{
    return (fmi2ValueReference)(vr - model_info.states_vr) < model_info.n_states;
}

/* Is vr a derivative that is not itself a state (so only the derivatives hook writes it)? */
static int is_computed_derivative(fmi2ValueReference vr)
{
    if (is_state(vr)) return 0;
    for (size_t i = 0; i < model_info.n_states; i++)
        if (model_info.derivative_vr[i] == vr) return 1;
    return 0;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    BEGIN("fmi2GetReal", MASK_GET);
    ASSERT_ARRAY(vr, nvr, value);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= model_info.n_real) {
            log_error(inst, "fmi2GetReal: value reference %u is not a Real variable", vr[i]);
            return finish(inst, fmi2Error);
        }
    }
    int derivatives = 0;
    for (size_t i = 0; i < nvr && model_info.n_states && inst->derivatives_dirty; i++)
        derivatives |= is_computed_derivative(vr[i]);
    fmi2Status status = derivatives ? refresh_derivatives(inst) : refresh_outputs(inst);
    if (status > fmi2Warning) return finish(inst, status);
    for (size_t i = 0; i < nvr; i++) value[i] = inst->r[vr[i]];
    return status;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    BEGIN("fmi2GetBoolean", MASK_GET);
    ASSERT_ARRAY(vr, nvr, value);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= model_info.n_boolean) {
            log_error(inst, "fmi2GetBoolean: value reference %u is not a Boolean variable",
                      vr[i]);
            return finish(inst, fmi2Error);
        }
    }
    for (size_t i = 0; i < nvr; i++) value[i] = inst->b[vr[i]] ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    BEGIN("fmi2GetInteger", MASK_GET);
    ASSERT_ARRAY(vr, nvr, value);
    if (nvr > 0) {
        log_error(inst, "fmi2GetInteger: value reference %u: this FMU has no Integer variable",
                  vr[0]);
        return finish(inst, fmi2Error);
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    BEGIN("fmi2GetString", MASK_GET);
    ASSERT_ARRAY(vr, nvr, value);
    if (nvr > 0) {
        log_error(inst, "fmi2GetString: value reference %u: this FMU has no String variable",
                  vr[0]);
        return finish(inst, fmi2Error);
    }
    return fmi2OK;
}

/* May a variable of this causality and variability be set in the current state? */
static const char *why_not_settable(const ModelInstance *inst, Causality causality,
                                    Variability variability)
{
    if (causality == CAUSALITY_OUTPUT) return "is an output";
    if (causality == CAUSALITY_CALCULATED_PARAMETER) return "is a calculated parameter";
    if (causality == CAUSALITY_LOCAL) return "is a local variable, computed by the model";
    if (causality == CAUSALITY_PARAMETER && variability == VARIABILITY_FIXED &&
        (inst->state & INITIALIZED))
        return "is a fixed parameter and cannot change after initialization";
    /* Between events only continuous-time inputs move (FMI 2.0, 3.2.3). */
    if (inst->state == STATE_CONTINUOUS_TIME &&
        !(causality == CAUSALITY_INPUT && variability == VARIABILITY_CONTINUOUS))
        return "is not a continuous-time input, and the instance is in continuous-time mode";
    return NULL;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    BEGIN("fmi2SetReal", MASK_SET);
    ASSERT_ARRAY(vr, nvr, value);
    /* Check every value before storing any, so a refused call changes nothing. */
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= model_info.n_real) {
            log_error(inst, "fmi2SetReal: value reference %u is not a Real variable", vr[i]);
            return finish(inst, fmi2Error);
        }
        const RealVariable *var = &model_info.reals[vr[i]];
        const char *why = why_not_settable(inst, var->causality, var->variability);
        char range[96];
        double v = value[i];
        if (why) {
            log_error(inst, "fmi2SetReal: %s = %g refused: %s", var->name, v, why);
            return finish(inst, fmi2Error);
        }
        if (real_out_of_range(var, v, range, sizeof range)) {
            log_error(inst, "fmi2SetReal: %s = %g refused: %s", var->name, v, range);
            return finish(inst, fmi2Error);
        }
    }
    for (size_t i = 0; i < nvr; i++) inst->r[vr[i]] = value[i];
    if (nvr > 0) values_changed(inst);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    BEGIN("fmi2SetBoolean", MASK_SET);
    ASSERT_ARRAY(vr, nvr, value);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= model_info.n_boolean) {
            log_error(inst, "fmi2SetBoolean: value reference %u is not a Boolean variable",
                      vr[i]);
            return finish(inst, fmi2Error);
        }
        const BooleanVariable *var = &model_info.booleans[vr[i]];
        const char *why = why_not_settable(inst, var->causality, var->variability);
        if (why) {
            log_error(inst, "fmi2SetBoolean: %s = %d refused: %s", var->name, value[i], why);
            return finish(inst, fmi2Error);
        }
    }
    for (size_t i = 0; i < nvr; i++) inst->b[vr[i]] = value[i] ? 1 : 0;
    if (nvr > 0) values_changed(inst);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    BEGIN("fmi2SetInteger", MASK_SET);
    ASSERT_ARRAY(vr, nvr, value);
    if (nvr > 0) {
        log_error(inst, "fmi2SetInteger: value reference %u: this FMU has no Integer variable",
                  vr[0]);
        return finish(inst, fmi2Error);
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    BEGIN("fmi2SetString", MASK_SET);
    ASSERT_ARRAY(vr, nvr, value);
    if (nvr > 0) {
        log_error(inst, "fmi2SetString: value reference %u: this FMU has no String variable",
                  vr[0]);
        return finish(inst, fmi2Error);
    }
    return fmi2OK;
}

/* ---- FMU state -------------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2GetFMUstate", ALL_BUT_START);
    ASSERT_NOT_NULL(FMUstate);
    return finish(inst, fmu_state_get(inst, FMUstate));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    BEGIN("fmi2SetFMUstate", ALL_BUT_START);
    ASSERT_NOT_NULL(FMUstate);
    return finish(inst, fmu_state_set(inst, FMUstate));
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2FreeFMUstate", ALL_BUT_START);
    ASSERT_NOT_NULL(FMUstate);
    fmi2Status status = fmu_state_free(inst, *FMUstate);
    if (status == fmi2OK) *FMUstate = NULL;
    return finish(inst, status);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    BEGIN("fmi2SerializedFMUstateSize", ALL_BUT_START);
    ASSERT_NOT_NULL(FMUstate);
    ASSERT_NOT_NULL(size);
    if (!fmu_state_owned(inst, fn, FMUstate)) return finish(inst, fmi2Error);
    *size = fmu_state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte data[],
                                 size_t size)
{
    BEGIN("fmi2SerializeFMUstate", ALL_BUT_START);
    ASSERT_NOT_NULL(FMUstate);
    ASSERT_NOT_NULL(data);
    return finish(inst, fmu_state_serialize(inst, FMUstate, data, size));
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    BEGIN("fmi2DeSerializeFMUstate", ALL_BUT_START);
    ASSERT_NOT_NULL(serializedState);
    ASSERT_NOT_NULL(FMUstate);
    return finish(inst, fmu_state_deserialize(inst, serializedState, size, FMUstate));
}

/* ---- directional derivatives ------------------------------------------------------ */

static int is_derivative(fmi2ValueReference vr)
{
    for (size_t i = 0; i < model_info.n_states; i++)
        if (model_info.derivative_vr[i] == vr) return 1;
    return 0;
}

/* 1 if every value reference is a Real variable that may be a known (an input; in Model
   Exchange also a state; in initialization mode also a parameter, as InitialUnknowns depend on
   them) or, with unknown set, an unknown (an output; in Model Exchange also a derivative); else
   logs which is not. */
static int all_may_be(ModelInstance *inst, const char *fn, const char *argument,
                      const fmi2ValueReference vr[], size_t n, int unknown)
{
    int me = inst->type == fmi2ModelExchange, init = inst->state == STATE_INITIALIZATION;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= model_info.n_real) {
            log_error(inst, "%s: %s[%llu] = %u is not a Real variable", fn, argument,
                      (unsigned long long)i, vr[i]);
            return 0;
        }
        Causality causality = model_info.reals[vr[i]].causality;
        int ok = unknown ? causality == CAUSALITY_OUTPUT || (me && is_derivative(vr[i]))
                         : causality == CAUSALITY_INPUT || (me && is_state(vr[i])) ||
                               (init && causality == CAUSALITY_PARAMETER);
        if (!ok) {
            log_error(inst, "%s: %s[%llu] = %u (%s) is not %s", fn, argument,
                      (unsigned long long)i, vr[i], model_info.reals[vr[i]].name,
                      unknown ? (me ? "an output or a state derivative" : "an output")
                              : (me ? "an input or a state (or in initialization mode a parameter)"
                                    : "an input (or in initialization mode a parameter)"));
            return 0;
        }
    }
    return 1;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    BEGIN("fmi2GetDirectionalDerivative", MASK_GET);
    unsigned interface = inst->type == fmi2ModelExchange ? INTERFACE_MODEL_EXCHANGE
                                                         : INTERFACE_CO_SIMULATION;
    if (!model_info.directional_derivative || !(model_info.directional_derivative_in & interface)) {
        log_error(inst, "fmi2GetDirectionalDerivative: not provided in %s "
                        "(providesDirectionalDerivative is false there)",
                  interface == INTERFACE_MODEL_EXCHANGE ? "Model Exchange" : "co-simulation");
        return finish(inst, fmi2Error);
    }
    ASSERT_ARRAY(vUnknown_ref, nUnknown, dvUnknown);
    ASSERT_ARRAY(vKnown_ref, nKnown, dvKnown);
    /* The knowns are distinct inputs, so there can be no more of them than Real variables: a
       larger count is a count that does not match its arrays (checked before reading them). */
    if (nKnown > model_info.n_real) {
        log_error(inst, "%s: nKnown = %llu exceeds the %llu Real variables", fn,
                  (unsigned long long)nKnown, (unsigned long long)model_info.n_real);
        return finish(inst, fmi2Error);
    }
    if (!all_may_be(inst, fn, "vUnknown_ref", vUnknown_ref, nUnknown, 1) ||
        !all_may_be(inst, fn, "vKnown_ref", vKnown_ref, nKnown, 0))
        return finish(inst, fmi2Error);
    for (size_t i = 0; i < nKnown; i++) {
        if (!isfinite(dvKnown[i])) {
            log_error(inst, "%s: dvKnown[%llu] = %g (seed of %s) is not a finite number", fn,
                      (unsigned long long)i, dvKnown[i], model_info.reals[vKnown_ref[i]].name);
            return finish(inst, fmi2Error);
        }
        for (size_t j = 0; j < i; j++) {
            if (vKnown_ref[j] == vKnown_ref[i]) {
                log_error(inst, "%s: vKnown_ref lists %s twice (indexes %llu and %llu): its seed "
                                "is ambiguous", fn, model_info.reals[vKnown_ref[i]].name,
                          (unsigned long long)j, (unsigned long long)i);
                return finish(inst, fmi2Error);
            }
        }
    }
    return finish(inst, model_info.directional_derivative(inst, vUnknown_ref, nUnknown, vKnown_ref,
                                                          nKnown, dvKnown, dvUnknown));
}

/* ---- capabilities this FMU does not have ------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    BEGIN_OF("fmi2SetRealInputDerivatives", MASK_SET, fmi2CoSimulation);
    (void)vr; (void)nvr; (void)order; (void)value;
    log_error(inst, "fmi2SetRealInputDerivatives: not provided "
                    "(canInterpolateInputs is false)");
    return finish(inst, fmi2Error);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    BEGIN_OF("fmi2GetRealOutputDerivatives", MASK_GET, fmi2CoSimulation);
    (void)vr; (void)nvr; (void)order; (void)value;
    log_error(inst, "fmi2GetRealOutputDerivatives: not provided "
                    "(maxOutputDerivativeOrder is 0)");
    return finish(inst, fmi2Error);
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    BEGIN_OF("fmi2CancelStep", ALL_BUT_START, fmi2CoSimulation);
    log_error(inst, "fmi2CancelStep: no step is in progress (steps are synchronous)");
    return finish(inst, fmi2Error);
}

/* ---- stepping --------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    BEGIN_OF("fmi2DoStep", STATE_STEP_COMPLETE, fmi2CoSimulation);
    (void)noSetFMUStatePriorToCurrentPoint;
    double t = currentCommunicationPoint, h = communicationStepSize;
    if (!isfinite(h) || h <= 0) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %g must be finite and positive", h);
        return finish(inst, fmi2Error);
    }
    /* Within round-off, never within a fraction of this step or the last: the point the last
       step started from is refused at any time. */
    if (!isfinite(t) || fabs(t - inst->time) > time_tolerance(inst->time, fmin(h, inst->last_step))) {
        log_error(inst, "fmi2DoStep: currentCommunicationPoint = %.17g is not the FMU's time "
                        "%.17g", t, inst->time);
        return finish(inst, fmi2Error);
    }
    if (too_short_at(t + h, h)) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %g is too short to be resolved at "
                        "t = %.17g (a double there is %g s apart); use longer steps or a "
                        "start time nearer 0", h, t, nextafter(fabs(t), INFINITY) - fabs(t));
        return finish(inst, fmi2Error);
    }
    /* The master's clock is the reference (the FMU's differs by round-off only): a time the
       FMU summed itself would drift off the master's at large times. */
    if (t != inst->time) {
        inst->time = t;
        inst->outputs_dirty = 1;
    }
    fmi2Status status = model_info.do_step(inst, h);
    if (status == fmi2Discard) inst->state = STATE_STEP_FAILED;
    if (status <= fmi2Warning) inst->last_step = h;
    values_changed(inst);
    return finish(inst, status);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    BEGIN_OF("fmi2GetStatus", MASK_STATUS, fmi2CoSimulation);
    (void)s; (void)value;
    return fmi2Discard;  /* fmi2DoStepStatus exists only for asynchronous steps */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    BEGIN_OF("fmi2GetRealStatus", MASK_STATUS, fmi2CoSimulation);
    ASSERT_NOT_NULL(value);
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = inst->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    BEGIN_OF("fmi2GetIntegerStatus", MASK_STATUS, fmi2CoSimulation);
    (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    BEGIN_OF("fmi2GetBooleanStatus", MASK_STATUS, fmi2CoSimulation);
    ASSERT_NOT_NULL(value);
    if (s != fmi2Terminated) return fmi2Discard;
    *value = inst->terminated_by_model ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    BEGIN_OF("fmi2GetStringStatus", MASK_STATUS, fmi2CoSimulation);
    (void)s; (void)value;
    return fmi2Discard;
}

/* ---- Model Exchange (FMI 2.0, chapter 3) --------------------------------------------- */

/* The model has no time events: an event stops the integrator where the right-hand side
   switches (the event indicators), and fmi2NewDiscreteStates takes the branch of the state
   reached (ModelInfo.update_discrete), held until the next event. */

static fmi2Status update_discrete(ModelInstance *inst)
{
    if (!model_info.update_discrete) return fmi2OK;
    fmi2Status status = refresh_outputs(inst);
    if (status > fmi2Warning) return status;
    fmi2Status updated = model_info.update_discrete(inst);
    values_changed(inst);   /* the derivatives may take another branch */
    return updated > status ? updated : status;
}

/* nx must be the model's count: the arrays are that long. */
static int count_matches(ModelInstance *inst, const char *fn, const char *what, size_t n,
                         size_t expected)
{
    if (n == expected) return 1;
    log_error(inst, "%s: %s = %llu, and this FMU has %llu", fn, what, (unsigned long long)n,
              (unsigned long long)expected);
    return 0;
}

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    BEGIN_OF("fmi2EnterEventMode", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME, fmi2ModelExchange);
    inst->state = STATE_EVENT_MODE;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *fmi2eventInfo)
{
    BEGIN_OF("fmi2NewDiscreteStates", STATE_EVENT_MODE, fmi2ModelExchange);
    ASSERT_NOT_NULL(fmi2eventInfo);
    fmi2Status status = update_discrete(inst);
    if (status > fmi2Warning) return finish(inst, status);
    fmi2eventInfo->newDiscreteStatesNeeded = fmi2False;
    fmi2eventInfo->terminateSimulation = fmi2False;
    fmi2eventInfo->nominalsOfContinuousStatesChanged = fmi2False;
    fmi2eventInfo->valuesOfContinuousStatesChanged = fmi2False;
    fmi2eventInfo->nextEventTimeDefined = fmi2False;
    fmi2eventInfo->nextEventTime = 0;
    return status;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    BEGIN_OF("fmi2EnterContinuousTimeMode", STATE_EVENT_MODE, fmi2ModelExchange);
    fmi2Status status = update_discrete(inst);   /* for an importer that skipped the iteration */
    if (status > fmi2Warning) return finish(inst, status);
    inst->state = STATE_CONTINUOUS_TIME;
    return status;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                       fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode,
                                       fmi2Boolean *terminateSimulation)
{
    BEGIN_OF("fmi2CompletedIntegratorStep", STATE_CONTINUOUS_TIME, fmi2ModelExchange);
    (void)noSetFMUStatePriorToCurrentPoint;
    ASSERT_NOT_NULL(enterEventMode);
    ASSERT_NOT_NULL(terminateSimulation);
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    BEGIN_OF("fmi2SetTime", STATE_EVENT_MODE | STATE_CONTINUOUS_TIME, fmi2ModelExchange);
    if (!isfinite(time)) {
        log_error(inst, "fmi2SetTime: time = %g is not finite", time);
        return finish(inst, fmi2Error);
    }
    inst->time = time;
    values_changed(inst);
    return fmi2OK;
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    BEGIN_OF("fmi2SetContinuousStates", STATE_CONTINUOUS_TIME, fmi2ModelExchange);
    if (!count_matches(inst, fn, "nx", nx, model_info.n_states)) return finish(inst, fmi2Error);
    ASSERT_NOT_NULL(x);
    /* Check every value before storing any, so a refused call changes nothing. */
    for (size_t i = 0; i < nx; i++) {
        const RealVariable *var = &model_info.reals[model_info.states_vr + i];
        char why[96];
        if (real_out_of_range(var, x[i], why, sizeof why)) {
            log_error(inst, "fmi2SetContinuousStates: x[%llu] = %g (%s) refused: %s",
                      (unsigned long long)i, x[i], var->name, why);
            return finish(inst, fmi2Error);
        }
    }
    memcpy(&inst->r[model_info.states_vr], x, nx * sizeof(double));
    values_changed(inst);
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    BEGIN_OF("fmi2GetContinuousStates", MASK_ME_GET, fmi2ModelExchange);
    if (!count_matches(inst, fn, "nx", nx, model_info.n_states)) return finish(inst, fmi2Error);
    ASSERT_NOT_NULL(x);
    fmi2Status status = refresh_outputs(inst);   /* in initialization mode, the initial state */
    if (status > fmi2Warning) return finish(inst, status);
    memcpy(x, &inst->r[model_info.states_vr], nx * sizeof(double));
    return status;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    BEGIN_OF("fmi2GetDerivatives", MASK_ME_GET, fmi2ModelExchange);
    if (!count_matches(inst, fn, "nx", nx, model_info.n_states)) return finish(inst, fmi2Error);
    ASSERT_NOT_NULL(derivatives);
    fmi2Status status = refresh_derivatives(inst);
    if (status > fmi2Warning) return finish(inst, status);   /* fmi2Discard: not finite here */
    for (size_t i = 0; i < nx; i++) derivatives[i] = inst->r[model_info.derivative_vr[i]];
    return status;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    BEGIN_OF("fmi2GetEventIndicators", MASK_ME_GET, fmi2ModelExchange);
    if (!count_matches(inst, fn, "ni", ni, model_info.n_event_indicators))
        return finish(inst, fmi2Error);
    if (ni == 0) return fmi2OK;
    ASSERT_NOT_NULL(eventIndicators);
    fmi2Status status = refresh_outputs(inst);
    if (status > fmi2Warning) return finish(inst, status);
    fmi2Status computed = model_info.event_indicators(inst, eventIndicators);
    return finish(inst, computed > status ? computed : status);
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    BEGIN_OF("fmi2GetNominalsOfContinuousStates", STATE_INSTANTIATED | MASK_ME_GET,
             fmi2ModelExchange);
    if (!count_matches(inst, fn, "nx", nx, model_info.n_states)) return finish(inst, fmi2Error);
    ASSERT_NOT_NULL(x_nominal);
    /* No state declares a nominal: FMI's default, 1, for each. */
    for (size_t i = 0; i < nx; i++) x_nominal[i] = 1.0;
    return fmi2OK;
}
