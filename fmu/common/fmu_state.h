/* FMU state as plain data: a versioned header, then the instance's values. The same bytes
 * serve as the in-memory fmi2FMUstate and as the serialized form, so a state restores in
 * another process (no pointers are saved). */
#ifndef FMU_STATE_H
#define FMU_STATE_H

#include "fmu_model.h"

size_t fmu_state_size(void);
fmi2Status fmu_state_get(ModelInstance *inst, fmi2FMUstate *state);
fmi2Status fmu_state_set(ModelInstance *inst, fmi2FMUstate state);
void fmu_state_free(ModelInstance *inst, fmi2FMUstate state);
fmi2Status fmu_state_deserialize(ModelInstance *inst, const fmi2Byte *data, size_t size,
                                 fmi2FMUstate *state);

#endif
