/* The H-infinity controller's glue: its generated law and its tuning check. */
#include "sampled_controller.h"

static fmi2Status prepare(ModelInstance *inst, const char *function)
{
    double w_us = inst->r[VR_w_us], w_uc = inst->r[VR_w_uc], gamma = inst->r[VR_gamma];
    double bound = w_us > w_uc ? w_us : w_uc;
    if (!(gamma > bound)) {
        log_error(inst, "%s: gamma = %g must exceed max(w_us, w_uc) = %g", function, gamma, bound);
        return fmi2Error;
    }
    return fmi2OK;
}

const ControllerLaw controller_law = {
    .sample = SAMPLE_FUNCTION,
    .tuning_vr = VR_w_us,
    .prepare = prepare,
};
