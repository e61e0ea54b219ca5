#include <stdint.h>
#include <string.h>

#include "fmu_state.h"

#define STATE_MAGIC 0x55414d53u  /* "UAMS"; also detects a state from another byte order */
#define STATE_VERSION 1u

typedef struct {
    uint32_t magic;
    uint32_t version;
    uint64_t size;
    char guid[48];
    uint64_t n_real, n_boolean, n_internal;
    int32_t machine_state, outputs_dirty, terminated_by_model, reserved;
    double start_time, time;
} StateHeader;

size_t fmu_state_size(void)
{
    return sizeof(StateHeader) +
           (model_info.n_real + model_info.n_internal) * sizeof(double) +
           model_info.n_boolean * sizeof(int32_t);
}

static void write_state(const ModelInstance *inst, unsigned char *data)
{
    StateHeader h;
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.version = STATE_VERSION;
    h.size = fmu_state_size();
    strncpy(h.guid, model_info.guid, sizeof h.guid - 1);
    h.n_real = model_info.n_real;
    h.n_boolean = model_info.n_boolean;
    h.n_internal = model_info.n_internal;
    h.machine_state = (int32_t)inst->state;
    h.outputs_dirty = inst->outputs_dirty;
    h.terminated_by_model = inst->terminated_by_model;
    h.start_time = inst->start_time;
    h.time = inst->time;
    memcpy(data, &h, sizeof h);
    data += sizeof h;
    memcpy(data, inst->r, model_info.n_real * sizeof(double));
    data += model_info.n_real * sizeof(double);
    memcpy(data, inst->internal, model_info.n_internal * sizeof(double));
    data += model_info.n_internal * sizeof(double);
    for (size_t i = 0; i < model_info.n_boolean; i++) {
        int32_t v = inst->b[i];
        memcpy(data + i * sizeof v, &v, sizeof v);
    }
}

/* NULL if the bytes are a state of this model, else why not. */
static const char *invalid_state(const fmi2Byte *data, size_t size)
{
    StateHeader h;
    if (size < sizeof h) return "shorter than its header";
    memcpy(&h, data, sizeof h);
    if (h.magic != STATE_MAGIC) return "not an FMU state of this project (bad magic)";
    if (h.version != STATE_VERSION) return "saved by another version of the state format";
    if (h.size != fmu_state_size() || size < fmu_state_size()) return "of the wrong size";
    if (strncmp(h.guid, model_info.guid, sizeof h.guid) != 0) return "saved by another model";
    if (h.n_real != model_info.n_real || h.n_boolean != model_info.n_boolean ||
        h.n_internal != model_info.n_internal)
        return "of another variable layout";
    switch (h.machine_state) {
    case STATE_INSTANTIATED: case STATE_INITIALIZATION: case STATE_STEP_COMPLETE:
    case STATE_STEP_FAILED: case STATE_TERMINATED: case STATE_ERROR:
        return NULL;
    default:
        return "in an unknown machine state";
    }
}

fmi2Status fmu_state_get(ModelInstance *inst, fmi2FMUstate *state)
{
    /* Reuse a state the caller passes back in, as FMI 2.0 allows. */
    unsigned char *data = *state;
    if (!data) data = inst->cb.allocateMemory(fmu_state_size(), 1);
    if (!data) {
        log_error(inst, "fmi2GetFMUstate: out of memory for %zu bytes", fmu_state_size());
        return fmi2Error;
    }
    write_state(inst, data);
    *state = data;
    return fmi2OK;
}

fmi2Status fmu_state_set(ModelInstance *inst, fmi2FMUstate state)
{
    const unsigned char *data = state;
    const char *why = invalid_state(state, fmu_state_size());
    if (why) {
        log_error(inst, "fmi2SetFMUstate: FMUstate is %s", why);
        return fmi2Error;
    }
    StateHeader h;
    memcpy(&h, data, sizeof h);
    data += sizeof h;
    memcpy(inst->r, data, model_info.n_real * sizeof(double));
    data += model_info.n_real * sizeof(double);
    memcpy(inst->internal, data, model_info.n_internal * sizeof(double));
    data += model_info.n_internal * sizeof(double);
    for (size_t i = 0; i < model_info.n_boolean; i++) {
        int32_t v;
        memcpy(&v, data + i * sizeof v, sizeof v);
        inst->b[i] = v;
    }
    inst->state = (InstanceState)h.machine_state;
    inst->outputs_dirty = h.outputs_dirty;
    inst->terminated_by_model = h.terminated_by_model;
    inst->start_time = h.start_time;
    inst->time = h.time;
    return fmi2OK;
}

void fmu_state_free(ModelInstance *inst, fmi2FMUstate state)
{
    if (state) inst->cb.freeMemory(state);
}

fmi2Status fmu_state_deserialize(ModelInstance *inst, const fmi2Byte *data, size_t size,
                                 fmi2FMUstate *state)
{
    const char *why = invalid_state(data, size);
    if (why) {
        log_error(inst, "fmi2DeSerializeFMUstate: serializedState is %s", why);
        return fmi2Error;
    }
    unsigned char *copy = *state;
    if (!copy) copy = inst->cb.allocateMemory(fmu_state_size(), 1);
    if (!copy) {
        log_error(inst, "fmi2DeSerializeFMUstate: out of memory for %zu bytes", fmu_state_size());
        return fmi2Error;
    }
    memcpy(copy, data, fmu_state_size());
    *state = copy;
    return fmi2OK;
}
