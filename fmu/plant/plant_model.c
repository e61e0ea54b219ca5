/* The plant FMU's model: state = (q, qd) outputs, stepped by the generated RK4. */
#include <math.h>
#include <string.h>

#include "generated_call.h"

#define STEP_COUNT 0  /* internal[0]: RK4 steps since the start time; time = start + n h_int */
/* One RK4 step takes about 3 us: with this bound an fmi2DoStep returns within about 30 s,
   whatever step and h_int it is given (10 s of model time at the smallest h_int). */
#define MAX_STEPS_PER_CALL 10000000L
/* The calls below set these many arguments and results of each generated function. */
STATIC_CHECK(rk4_step_inputs_all_set, PLANT_RK4_STEP_N_IN == 6);
STATIC_CHECK(environment_size, N_joint_friction == 3);
STATIC_CHECK(rk4_step_outputs_all_set, PLANT_RK4_STEP_N_OUT == 1);
STATIC_CHECK(end_effector_inputs_all_set, PLANT_END_EFFECTOR_N_IN == 2);
STATIC_CHECK(end_effector_outputs_all_set, PLANT_END_EFFECTOR_N_OUT == 1);

typedef struct {
    Scratch call;
    double x_next[2 * N_q];
} PlantScratch;

static fmi2Status compute_end_effector(ModelInstance *inst)
{
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    s->arg[PLANT_END_EFFECTOR_IN_q] = &inst->r[VR_q];
    s->arg[PLANT_END_EFFECTOR_IN_p] = &inst->r[VR_m_q];
    s->res[PLANT_END_EFFECTOR_OUT_p_ee] = &inst->r[VR_p_ee];
    plant_end_effector(s->arg, s->res, s->iw, s->w, 0);
    return fmi2OK;
}

static fmi2Status initialize(ModelInstance *inst)
{
    memcpy(&inst->r[VR_q], &inst->r[VR_q0], N_q * sizeof(double));
    memcpy(&inst->r[VR_qd], &inst->r[VR_qd0], N_qd * sizeof(double));
    inst->internal[STEP_COUNT] = 0;
    return compute_end_effector(inst);
}

static fmi2Status update_outputs(ModelInstance *inst)
{
    /* Before the first step the state is the initial one; then it only changes in a step. */
    if (inst->state == STATE_INITIALIZATION) return initialize(inst);
    return fmi2OK;
}

static fmi2Status do_step(ModelInstance *inst, double h)
{
    PlantScratch *ps = inst->scratch;
    Scratch *s = &ps->call;
    double h_int = inst->r[VR_h_int];
    long n = whole_steps(inst, "fmi2DoStep", "communicationStepSize", h, "h_int", h_int);
    if (n == 0) return fmi2Error;
    if (n > MAX_STEPS_PER_CALL) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %.17g needs %ld RK4 steps of "
                        "h_int = %g, more than the %ld one call may take (so that a call "
                        "returns in bounded time); use shorter communication steps", h, n,
                  h_int, MAX_STEPS_PER_CALL);
        return fmi2Error;
    }
    if (!check_finite(inst, "fmi2DoStep", &inst->r[VR_Gamma], N_Gamma, VR_Gamma) ||
        !check_finite(inst, "fmi2DoStep", &inst->r[VR_delta], N_delta, VR_delta))
        return fmi2Error;
    /* The plant-only terms in the order of cosim/model.py ENVIRONMENT. */
    double env[6] = {inst->b[VR_ground_contact] ? 1.0 : 0.0, inst->r[VR_k_ground], inst->r[VR_c_ground],
                     inst->r[VR_joint_friction], inst->r[VR_joint_friction + 1],
                     inst->r[VR_joint_friction + 2]};
    double *x = &inst->r[VR_q];  /* q and qd are adjacent */
    s->arg[PLANT_RK4_STEP_IN_x] = x;
    s->arg[PLANT_RK4_STEP_IN_Gamma] = &inst->r[VR_Gamma];
    s->arg[PLANT_RK4_STEP_IN_delta] = &inst->r[VR_delta];
    s->arg[PLANT_RK4_STEP_IN_p] = &inst->r[VR_m_q];
    s->arg[PLANT_RK4_STEP_IN_env] = env;
    s->arg[PLANT_RK4_STEP_IN_h] = &h_int;
    s->res[PLANT_RK4_STEP_OUT_x_next] = ps->x_next;
    for (long k = 0; k < n; k++) {
        plant_rk4_step(s->arg, s->res, s->iw, s->w, 0);
        for (int i = 0; i < 2 * N_q; i++) {
            if (!isfinite(ps->x_next[i])) {
                /* Keep the last finite state; the master may read it and the time. */
                log_error(inst, "fmi2DoStep: state %s became %g at t = %.17g; step discarded",
                          model_info.reals[VR_q + i].name, ps->x_next[i],
                          inst->start_time + (inst->internal[STEP_COUNT] + 1) * h_int);
                compute_end_effector(inst);
                return fmi2Discard;
            }
        }
        memcpy(x, ps->x_next, sizeof ps->x_next);
        inst->internal[STEP_COUNT] += 1;
        inst->time = inst->start_time + inst->internal[STEP_COUNT] * h_int;
    }
    return compute_end_effector(inst);
}

const ModelInfo model_info = {
    .identifier = MODEL_IDENTIFIER,
    .guid = MODEL_GUID,
    .n_real = N_REAL,
    .n_boolean = N_BOOLEAN,
    .n_internal = 1,
    .reals = model_reals,
    .booleans = model_booleans,
    .scratch_bytes = sizeof(PlantScratch),
    .initialize = initialize,
    .update_outputs = update_outputs,
    .do_step = do_step,
};
