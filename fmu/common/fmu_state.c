#include <math.h>
#include <stdint.h>
#include <stdio.h>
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

/* One state of an instance: the list link, then the state's bytes (the serialized form). */
struct StateNode {
    StateNode *next;
    double bytes[];   /* double: the payload is read as doubles */
};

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

/* NULL if the header is one of this model's states that this instance's interface can be
   in, else why not. */
static const char *invalid_header(const ModelInstance *inst, const fmi2Byte *data, size_t size)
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
    if (!isfinite(h.start_time) || !isfinite(h.time)) return "at a time that is not finite";
    if ((h.outputs_dirty != 0 && h.outputs_dirty != 1) ||
        (h.terminated_by_model != 0 && h.terminated_by_model != 1))
        return "holding a flag that is neither 0 nor 1";
    switch (h.machine_state) {
    case STATE_INSTANTIATED: case STATE_INITIALIZATION: case STATE_STEP_COMPLETE:
    case STATE_STEP_FAILED: case STATE_TERMINATED: case STATE_ERROR:
    case STATE_EVENT_MODE: case STATE_CONTINUOUS_TIME:
        break;
    default:
        return "in an unknown machine state";
    }
    /* A co-simulation step state means nothing to Model Exchange, and event mode nothing to
       co-simulation; the states both interfaces share restore into either. */
    if (!(h.machine_state & (inst->type == fmi2ModelExchange ? STATES_MODEL_EXCHANGE
                                                             : STATES_CO_SIMULATION)))
        return "in a machine state of the other interface";
    return NULL;
}

/* 1 if the bytes are a state this instance may take on: a valid header, every Real within
   its variable's limits, every internal value finite, every Boolean 0 or 1; else logs. */
static int valid_state(ModelInstance *inst, const char *function, const fmi2Byte *data,
                       size_t size)
{
    const char *why = invalid_header(inst, data, size);
    if (why) {
        log_error(inst, "%s: the FMU state is %s", function, why);
        return 0;
    }
    const unsigned char *reals = (const unsigned char *)data + sizeof(StateHeader);
    const unsigned char *internal = reals + model_info.n_real * sizeof(double);
    const unsigned char *p = reals;
    char reason[160];
    for (size_t i = 0; i < model_info.n_real; i++, p += sizeof(double)) {
        double v;
        memcpy(&v, p, sizeof v);
        if (real_out_of_range(&model_info.reals[i], v, reason, sizeof reason)) {
            log_error(inst, "%s: the FMU state holds %s = %g: %s", function,
                      model_info.reals[i].name, v, reason);
            return 0;
        }
    }
    for (size_t i = 0; i < model_info.n_internal; i++, p += sizeof(double)) {
        double v;
        memcpy(&v, p, sizeof v);
        if (!isfinite(v)) {
            log_error(inst, "%s: the FMU state holds internal value %llu = %g: not a finite number",
                      function, (unsigned long long)i, v);
            return 0;
        }
    }
    for (size_t i = 0; i < model_info.n_boolean; i++, p += sizeof(int32_t)) {
        int32_t v;
        memcpy(&v, p, sizeof v);
        if (v != 0 && v != 1) {
            log_error(inst, "%s: the FMU state holds %s = %d: a Boolean is 0 or 1", function,
                      model_info.booleans[i].name, (int)v);
            return 0;
        }
    }
    StateHeader h;
    memcpy(&h, data, sizeof h);
    if (model_info.invalid_internal &&
        model_info.invalid_internal(reals, internal, h.start_time, h.time, reason, sizeof reason)) {
        log_error(inst, "%s: the FMU state holds %s", function, reason);
        return 0;
    }
    return 1;
}

int fmu_state_owned(ModelInstance *inst, const char *function, fmi2FMUstate state)
{
    /* Compare pointers only: a pointer that is not ours is never dereferenced. */
    for (const StateNode *node = inst->states; node; node = node->next)
        if ((const void *)node == state) return 1;
    log_error(inst, "%s: FMUstate %p is not a state of this instance (not made by its "
                    "fmi2GetFMUstate or fmi2DeSerializeFMUstate, or already freed)",
              function, (void *)state);
    return 0;
}

static StateNode *new_state(ModelInstance *inst, const char *function)
{
    StateNode *node = inst->cb.allocateMemory(1, sizeof(StateNode) + fmu_state_size());
    if (!node) {
        log_error(inst, "%s: out of memory for %llu bytes", function,
                  (unsigned long long)fmu_state_size());
        return NULL;
    }
    node->next = inst->states;
    inst->states = node;
    return node;
}

fmi2Status fmu_state_get(ModelInstance *inst, fmi2FMUstate *state)
{
    StateNode *node = *state;
    if (node && !fmu_state_owned(inst, "fmi2GetFMUstate", node)) return fmi2Error;
    if (!node) node = new_state(inst, "fmi2GetFMUstate");
    if (!node) return fmi2Error;
    write_state(inst, (unsigned char *)node->bytes);
    *state = node;
    return fmi2OK;
}

fmi2Status fmu_state_set(ModelInstance *inst, fmi2FMUstate state)
{
    if (!fmu_state_owned(inst, "fmi2SetFMUstate", state)) return fmi2Error;
    const unsigned char *data = (const unsigned char *)((StateNode *)state)->bytes;
    if (!valid_state(inst, "fmi2SetFMUstate", (const fmi2Byte *)data, fmu_state_size()))
        return fmi2Error;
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
    inst->derivatives_dirty = 1;   /* not saved: recomputed from the restored values */
    inst->terminated_by_model = h.terminated_by_model;
    inst->start_time = h.start_time;
    inst->time = h.time;
    inst->last_step = INFINITY;   /* a restored state goes on from its own time */
    return fmi2OK;
}

fmi2Status fmu_state_free(ModelInstance *inst, fmi2FMUstate state)
{
    if (!state) return fmi2OK;   /* nothing to free, as for free(NULL) */
    if (!fmu_state_owned(inst, "fmi2FreeFMUstate", state)) return fmi2Error;
    StateNode **link = &inst->states;
    while (*link != state) link = &(*link)->next;
    *link = (*link)->next;
    inst->cb.freeMemory(state);
    return fmi2OK;
}

void fmu_state_free_all(ModelInstance *inst)
{
    while (inst->states) {
        StateNode *next = inst->states->next;
        inst->cb.freeMemory(inst->states);
        inst->states = next;
    }
}

fmi2Status fmu_state_serialize(ModelInstance *inst, fmi2FMUstate state, fmi2Byte *data,
                               size_t size)
{
    if (!fmu_state_owned(inst, "fmi2SerializeFMUstate", state)) return fmi2Error;
    if (size < fmu_state_size()) {
        log_error(inst, "fmi2SerializeFMUstate: size = %llu is less than the %llu bytes needed",
                  (unsigned long long)size, (unsigned long long)fmu_state_size());
        return fmi2Error;
    }
    memcpy(data, ((StateNode *)state)->bytes, fmu_state_size());
    return fmi2OK;
}

fmi2Status fmu_state_deserialize(ModelInstance *inst, const fmi2Byte *data, size_t size,
                                 fmi2FMUstate *state)
{
    if (!valid_state(inst, "fmi2DeSerializeFMUstate", data, size)) return fmi2Error;
    StateNode *node = new_state(inst, "fmi2DeSerializeFMUstate");
    if (!node) return fmi2Error;
    memcpy(node->bytes, data, fmu_state_size());
    *state = node;
    return fmi2OK;
}
