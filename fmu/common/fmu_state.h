/* FMU state as plain data: a versioned header, then the instance's values. The same bytes
 * serve as the in-memory fmi2FMUstate and as the serialized form, so a state restores in
 * another process (no pointers are saved). The instance owns every state it makes: a list
 * in the instance holds them, a pointer not on it is refused, and fmi2FreeInstance frees
 * those the caller did not. */
#ifndef FMU_STATE_H
#define FMU_STATE_H

#include "fmu_model.h"

size_t fmu_state_size(void);
/* fmi2GetFMUstate: into *state if it is one of this instance's states, else a new one. */
fmi2Status fmu_state_get(ModelInstance *inst, fmi2FMUstate *state);
fmi2Status fmu_state_set(ModelInstance *inst, fmi2FMUstate state);
fmi2Status fmu_state_free(ModelInstance *inst, fmi2FMUstate state);
void fmu_state_free_all(ModelInstance *inst);
fmi2Status fmu_state_serialize(ModelInstance *inst, fmi2FMUstate state, fmi2Byte *data,
                               size_t size);
/* Always a new state; *state on entry is not read (FMI 2.0 reuses only in fmi2GetFMUstate). */
fmi2Status fmu_state_deserialize(ModelInstance *inst, const fmi2Byte *data, size_t size,
                                 fmi2FMUstate *state);
/* 1 if state is one of this instance's states, else logs and returns 0. */
int fmu_state_owned(ModelInstance *inst, const char *function, fmi2FMUstate state);

#endif
