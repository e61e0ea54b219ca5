/* The W-infinity controller's glue: its generated law, and the Riccati pair solved at
 * initialization (generated too) into the calculated parameters Qw, Kw, F. */
#include <math.h>

#include "sampled_controller.h"

/* prepare sets these many arguments and results of winf_riccati. */
STATIC_CHECK(riccati_inputs_all_set, WINF_RICCATI_N_IN == 4);
STATIC_CHECK(riccati_outputs_all_set, WINF_RICCATI_N_OUT == 4);
/* A residual of eqs. 42-43 larger than this, relative to the weights, is no solution
   (a solver tolerance, not the time grid's). */
#define RICCATI_RELATIVE_RESIDUAL 1e-9

/* Solve the Riccati pair into Qw, Kw, F; its residual into residual. */
static void prepare_residual(ModelInstance *inst, double residual[])
{
    Scratch *s = inst->scratch;
    s->arg[WINF_RICCATI_IN_L0] = &inst->r[VR_L0];
    s->arg[WINF_RICCATI_IN_L1] = &inst->r[VR_L1];
    s->arg[WINF_RICCATI_IN_L2] = &inst->r[VR_L2];
    s->arg[WINF_RICCATI_IN_L3] = &inst->r[VR_L3];
    s->res[WINF_RICCATI_OUT_Qw] = &inst->r[VR_Qw];
    s->res[WINF_RICCATI_OUT_Kw] = &inst->r[VR_Kw];
    s->res[WINF_RICCATI_OUT_F] = &inst->r[VR_F];
    s->res[WINF_RICCATI_OUT_residual] = residual;
    winf_riccati(s->arg, s->res, s->iw, s->w, 0);
}

static fmi2Status prepare(ModelInstance *inst, const char *function)
{
    double residual[2 * N_Qw];
    prepare_residual(inst, residual);
    for (int i = 0; i < N_Qw; i++) {
        /* Each equation is a sum of terms of the size of L1 or L2; a solution leaves only
           round-off, anything larger means the weights are out of the solver's range. */
        double scale = inst->r[VR_L1 + i] + inst->r[VR_L2 + i];
        double worst = fmax(fabs(residual[i]), fabs(residual[N_Qw + i]));
        if (!(worst <= RICCATI_RELATIVE_RESIDUAL * scale) || !(inst->r[VR_Qw + i] > 0) || !(inst->r[VR_Kw + i] > 0)) {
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

/* Qw, Kw, F move with L0..L3 through the Riccati pair: one forward sweep of the generated
   winf_riccati_fwd carries the weights' seeds into theirs (prepare has solved it). */
STATIC_CHECK(riccati_forward_inputs_all_set, WINF_RICCATI_FWD_N_IN == 12);
STATIC_CHECK(riccati_forward_outputs_all_set, WINF_RICCATI_FWD_N_OUT == 4);

static void calculated_seeds(ModelInstance *inst, double seed[])
{
    Scratch *s = inst->scratch;
    double residual[2 * N_Qw];
    prepare_residual(inst, residual);
    s->arg[WINF_RICCATI_FWD_IN_L0] = &inst->r[VR_L0];
    s->arg[WINF_RICCATI_FWD_IN_L1] = &inst->r[VR_L1];
    s->arg[WINF_RICCATI_FWD_IN_L2] = &inst->r[VR_L2];
    s->arg[WINF_RICCATI_FWD_IN_L3] = &inst->r[VR_L3];
    s->arg[WINF_RICCATI_FWD_IN_out_Qw] = &inst->r[VR_Qw];
    s->arg[WINF_RICCATI_FWD_IN_out_Kw] = &inst->r[VR_Kw];
    s->arg[WINF_RICCATI_FWD_IN_out_F] = &inst->r[VR_F];
    s->arg[WINF_RICCATI_FWD_IN_out_residual] = residual;
    s->arg[WINF_RICCATI_FWD_IN_fwd_L0] = &seed[VR_L0];
    s->arg[WINF_RICCATI_FWD_IN_fwd_L1] = &seed[VR_L1];
    s->arg[WINF_RICCATI_FWD_IN_fwd_L2] = &seed[VR_L2];
    s->arg[WINF_RICCATI_FWD_IN_fwd_L3] = &seed[VR_L3];
    s->res[WINF_RICCATI_FWD_OUT_fwd_Qw] = &seed[VR_Qw];
    s->res[WINF_RICCATI_FWD_OUT_fwd_Kw] = &seed[VR_Kw];
    s->res[WINF_RICCATI_FWD_OUT_fwd_F] = &seed[VR_F];
    s->res[WINF_RICCATI_FWD_OUT_fwd_residual] = NULL;
    winf_riccati_fwd(s->arg, s->res, s->iw, s->w, 0);
}

const ControllerLaw controller_law = {
    .sample = SAMPLE_FUNCTION,
    .tuning_vr = VR_Y0,
    .prepare = prepare,
    .calculated_seeds = calculated_seeds,
};
