/* The LQR baseline's glue: its generated law. A linear law has nothing to check at
 * initialization beyond each value's limits, which the wrapper's setters enforce. */
#include "sampled_controller.h"

static fmi2Status prepare(ModelInstance *inst, const char *function)
{
    (void)inst;
    (void)function;
    return fmi2OK;
}

const ControllerLaw controller_law = {
    .sample = SAMPLE_FUNCTION,
    .tuning_vr = VR_K,
    .prepare = prepare,
};
