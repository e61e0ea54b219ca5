/* The W-infinity controller's glue: its generated law, and the Riccati pair solved at
 * initialization (generated too) into the calculated parameters Qw, Kw, F. */
#include <math.h>

#include "sampled_controller.h"

static fmi2Status prepare(ModelInstance *inst, const char *function)
{
    Scratch *s = inst->scratch;
    double residual[2 * N_Qw];
    s->arg[0] = &inst->r[VR_L0];
    s->arg[1] = &inst->r[VR_L1];
    s->arg[2] = &inst->r[VR_L2];
    s->arg[3] = &inst->r[VR_L3];
    s->res[0] = &inst->r[VR_Qw];
    s->res[1] = &inst->r[VR_Kw];
    s->res[2] = &inst->r[VR_F];
    s->res[3] = residual;
    winf_riccati(s->arg, s->res, s->iw, s->w, 0);
    for (int i = 0; i < N_Qw; i++) {
        /* Each equation is a sum of terms of the size of L1 or L2; a solution leaves only
           round-off, anything larger means the weights are out of the solver's range. */
        double scale = inst->r[VR_L1 + i] + inst->r[VR_L2 + i];
        double worst = fmax(fabs(residual[i]), fabs(residual[N_Qw + i]));
        if (!(worst <= 1e-9 * scale) || !(inst->r[VR_Qw + i] > 0) || !(inst->r[VR_Kw + i] > 0)) {
            log_error(inst, "%s: the Riccati pair (eqs. 42-43) has no positive solution for "
                            "%s = %g, %s = %g, %s = %g, %s = %g (residual %g)", function,
                      model_info.reals[VR_L0 + i].name, inst->r[VR_L0 + i],
                      model_info.reals[VR_L1 + i].name, inst->r[VR_L1 + i],
                      model_info.reals[VR_L2 + i].name, inst->r[VR_L2 + i],
                      model_info.reals[VR_L3 + i].name, inst->r[VR_L3 + i], worst);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

const ControllerLaw controller_law = {winf_sample, VR_Y0, prepare};
