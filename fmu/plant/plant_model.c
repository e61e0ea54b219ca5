/* The plant FMU's model: state = (q, qd) outputs, stepped by the generated RK4 in
 * co-simulation; in Model Exchange the importer integrates the generated derivatives, the very
 * function each RK4 stage evaluates (docs/interfaces.md#plant-model-exchange). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "generated_call.h"

/* One RK4 step takes 3 to 11 us (idle to loaded machine): with this bound an fmi2DoStep
   returns within about a second, whatever step and h_int it is given (100 s of model time at
   the default h_int, 0.1 s at the smallest). */
#define MAX_STEPS_PER_CALL 100000L
/* The calls below set these many arguments and results of each generated function. */
STATIC_CHECK(rk4_step_inputs_all_set, PLANT_RK4_STEP_N_IN == 6);
STATIC_CHECK(environment_size, N_joint_friction == 3);
STATIC_CHECK(rk4_step_outputs_all_set, PLANT_RK4_STEP_N_OUT == 1);
STATIC_CHECK(end_effector_inputs_all_set, PLANT_END_EFFECTOR_N_IN == 2);
STATIC_CHECK(end_effector_outputs_all_set, PLANT_END_EFFECTOR_N_OUT == 1);
STATIC_CHECK(derivatives_inputs_all_set, PLANT_DERIVATIVES_N_IN == 6);
STATIC_CHECK(derivatives_outputs_all_set, PLANT_DERIVATIVES_N_OUT == 1);
STATIC_CHECK(derivatives_forward_inputs_all_set, PLANT_DERIVATIVES_FWD_N_IN == 13);
STATIC_CHECK(derivatives_forward_outputs_all_set, PLANT_DERIVATIVES_FWD_N_OUT == 1);
STATIC_CHECK(end_effector_forward_inputs_all_set, PLANT_END_EFFECTOR_FWD_N_IN == 5);
STATIC_CHECK(end_effector_forward_outputs_all_set, PLANT_END_EFFECTOR_FWD_N_OUT == 1);
STATIC_CHECK(event_indicators_inputs_all_set, PLANT_EVENT_INDICATORS_N_IN == 2);
STATIC_CHECK(event_indicators_outputs_all_set, PLANT_EVENT_INDICATORS_N_OUT == 1);
STATIC_CHECK(contact_branch_inputs_all_set, PLANT_CONTACT_BRANCH_N_IN == 5);
STATIC_CHECK(contact_branch_outputs_all_set, PLANT_CONTACT_BRANCH_N_OUT == 1);
/* The states are q then qd, and der(q) is qd itself: only der(qd) = qdd is computed. */
STATIC_CHECK(states_are_q_and_qd, VR_STATES == VR_q && VR_qd == VR_q + N_q && N_STATES == 2 * N_q);
/* The forward derivatives take their functions' inputs first, at the same indexes. */
STATIC_CHECK(derivatives_forward_takes_the_inputs_first,
             PLANT_DERIVATIVES_FWD_IN_x == PLANT_DERIVATIVES_IN_x &&
             PLANT_DERIVATIVES_FWD_IN_Gamma == PLANT_DERIVATIVES_IN_Gamma &&
             PLANT_DERIVATIVES_FWD_IN_delta == PLANT_DERIVATIVES_IN_delta &&
             PLANT_DERIVATIVES_FWD_IN_p == PLANT_DERIVATIVES_IN_p &&
             PLANT_DERIVATIVES_FWD_IN_env == PLANT_DERIVATIVES_IN_env &&
             PLANT_DERIVATIVES_FWD_IN_contact == PLANT_DERIVATIVES_IN_contact);
#define N_ENV 6
#define N_X (2 * N_q)
/* internal[0], Model Exchange's branch of the floor force: 1 where the spring-damper acts.
   FMI 2.0 holds it between events (the right-hand side stays smooth for the integrator, the
   event indicators show the crossing) and it is updated at each event from the state. */
#define CONTACT 0
/* The model parameters the generated functions take as p: m_q .. mount_rpy, adjacent, then
   h_int; q0 and qd0 adjacent too, in the order of the state. */
#define N_MODEL_P (VR_h_int - VR_m_q)
STATIC_CHECK(model_parameters_end_at_h_int, VR_mount_rpy + N_mount_rpy == VR_h_int);
STATIC_CHECK(initial_state_adjacent, VR_qd0 == VR_q0 + N_q0 && N_q0 + N_qd0 == N_X);

typedef struct {
    Scratch call;
    double x_next[2 * N_q];
} PlantScratch;

/* The plant-only terms in the order of cosim/model.py ENVIRONMENT. */
static void environment(const ModelInstance *inst, double env[N_ENV])
{
    env[0] = inst->b[VR_ground_contact] ? 1.0 : 0.0;
    env[1] = inst->r[VR_k_ground];
    env[2] = inst->r[VR_c_ground];
    for (int i = 0; i < N_joint_friction; i++) env[3 + i] = inst->r[VR_joint_friction + i];
}

static fmi2Status compute_end_effector(ModelInstance *inst)
{
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    s->arg[PLANT_END_EFFECTOR_IN_q] = &inst->r[VR_q];
    s->arg[PLANT_END_EFFECTOR_IN_p] = &inst->r[VR_m_q];
    s->res[PLANT_END_EFFECTOR_OUT_p_ee] = &inst->r[VR_p_ee];
    plant_end_effector(s->arg, s->res, s->iw, s->w, 0);
    return fmi2OK;
}

/* The floor's branch at the current state (cosim.model.ground_contact_branch): in the floor's
   domains of the event indicators, and on their boundary the branch the motion enters. */
static double contact_now(ModelInstance *inst)
{
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    double env[N_ENV], contact;
    environment(inst, env);
    s->arg[PLANT_CONTACT_BRANCH_IN_x] = &inst->r[VR_q];
    s->arg[PLANT_CONTACT_BRANCH_IN_Gamma] = &inst->r[VR_Gamma];
    s->arg[PLANT_CONTACT_BRANCH_IN_delta] = &inst->r[VR_delta];
    s->arg[PLANT_CONTACT_BRANCH_IN_p] = &inst->r[VR_m_q];
    s->arg[PLANT_CONTACT_BRANCH_IN_env] = env;
    s->res[PLANT_CONTACT_BRANCH_OUT_contact] = &contact;
    plant_contact_branch(s->arg, s->res, s->iw, s->w, 0);
    return contact;
}

/* The branch the derivatives take: held in Model Exchange once initialized, else the state's. */
static double contact_branch(ModelInstance *inst)
{
    if (inst->type == fmi2ModelExchange && inst->state != STATE_INITIALIZATION)
        return inst->internal[CONTACT];
    return contact_now(inst);
}

/* At an event (and on entering continuous-time mode): the branch of the state reached. */
static fmi2Status update_discrete(ModelInstance *inst)
{
    inst->internal[CONTACT] = contact_now(inst);
    return fmi2OK;
}

static fmi2Status initialize(ModelInstance *inst)
{
    memcpy(&inst->r[VR_q], &inst->r[VR_q0], N_q * sizeof(double));
    memcpy(&inst->r[VR_qd], &inst->r[VR_qd0], N_qd * sizeof(double));
    update_discrete(inst);
    return compute_end_effector(inst);
}

/* A saved branch is 0 or 1. */
static int invalid_internal(const unsigned char *reals, const unsigned char *internal,
                            double start_time, double time, char *why, size_t size)
{
    (void)reals; (void)start_time; (void)time;
    double contact = stored_double(internal, CONTACT);
    if (contact == 0 || contact == 1) return 0;
    snprintf(why, size, "floor branch %g: 0 or 1", contact);
    return 1;
}

static fmi2Status update_outputs(ModelInstance *inst)
{
    /* Before the first step the state is the initial one; then in co-simulation it changes
       only in a step, which brings p_ee up to date, and in Model Exchange when the importer
       sets it. */
    if (inst->state == STATE_INITIALIZATION) return initialize(inst);
    return inst->type == fmi2ModelExchange ? compute_end_effector(inst) : fmi2OK;
}

/* h as whole RK4 steps of h_int and the rest, a last shorter step (0 for a multiple of h_int
   up to round-off: relative to the count, or that of the times at the step's end). A master
   on the h_int grid takes only whole steps, so its results do not depend on this. */
static double whole_steps(double h, double h_int, double t_end, double *rest)
{
    double n = floor(h / h_int + 0.5);
    double tol = fmax(TIME_TOLERANCE * n * h_int, time_tolerance(t_end, h_int));
    if (n >= 1 && fabs(h - n * h_int) <= tol) {
        *rest = 0;
        return n;
    }
    n = floor(h / h_int);
    *rest = h - n * h_int;
    return n;
}

static fmi2Status do_step(ModelInstance *inst, double h)
{
    PlantScratch *ps = inst->scratch;
    Scratch *s = &ps->call;
    double h_int = inst->r[VR_h_int], rest, t0 = inst->time;
    double n = whole_steps(h, h_int, t0 + h, &rest);
    double steps = n + (rest > 0);
    if (steps > MAX_STEPS_PER_CALL) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %.17g needs %.0f RK4 steps of "
                        "h_int = %g, more than the %ld one call may take (so that a call "
                        "returns within about a second); use shorter communication steps", h,
                  steps, h_int, MAX_STEPS_PER_CALL);
        return fmi2Error;
    }
    if (!check_finite(inst, "fmi2DoStep", &inst->r[VR_Gamma], N_Gamma, VR_Gamma) ||
        !check_finite(inst, "fmi2DoStep", &inst->r[VR_delta], N_delta, VR_delta))
        return fmi2Error;
    double env[N_ENV];
    environment(inst, env);
    double *x = &inst->r[VR_q];  /* q and qd are adjacent */
    double step = h_int;
    s->arg[PLANT_RK4_STEP_IN_x] = x;
    s->arg[PLANT_RK4_STEP_IN_Gamma] = &inst->r[VR_Gamma];
    s->arg[PLANT_RK4_STEP_IN_delta] = &inst->r[VR_delta];
    s->arg[PLANT_RK4_STEP_IN_p] = &inst->r[VR_m_q];
    s->arg[PLANT_RK4_STEP_IN_env] = env;
    s->arg[PLANT_RK4_STEP_IN_h] = &step;
    s->res[PLANT_RK4_STEP_OUT_x_next] = ps->x_next;
    /* n steps of h_int, then the rest: the time of each from its index (a sum of steps would
       drift at large times), and the step's end as the master has it. */
    for (double k = 0; k < steps; k++) {
        if (k == n) step = rest;
        double t_next = k < n ? t0 + (k + 1) * h_int : t0 + h;
        plant_rk4_step(s->arg, s->res, s->iw, s->w, 0);
        for (int i = 0; i < 2 * N_q; i++) {
            if (!isfinite(ps->x_next[i])) {
                /* Keep the last finite state; the master may read it and the time. */
                log_error(inst, "fmi2DoStep: state %s became %g at t = %.17g; step discarded",
                          model_info.reals[VR_q + i].name, ps->x_next[i], t_next);
                compute_end_effector(inst);
                return fmi2Discard;
            }
        }
        memcpy(x, ps->x_next, sizeof ps->x_next);
        inst->time = t_next;
    }
    inst->time = t0 + h;
    return compute_end_effector(inst);
}

/* ---- Model Exchange ------------------------------------------------------------------- */

/* xdot = f(x, Gamma, delta, p, env, contact) at the current values, env and the branch
   filled here and left pointed to by the scratch's arguments (the forward derivative takes the
   same); 0 (and logs) if not finite. */
static int state_derivative(ModelInstance *inst, const char *function, double env[N_ENV],
                            double *contact, double xdot[N_X])
{
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    *contact = contact_branch(inst);
    environment(inst, env);
    /* Inputs are checked when set; this guards a state restored from elsewhere. */
    if (!check_finite(inst, function, &inst->r[VR_Gamma], N_Gamma, VR_Gamma) ||
        !check_finite(inst, function, &inst->r[VR_delta], N_delta, VR_delta))
        return 0;
    s->arg[PLANT_DERIVATIVES_IN_x] = &inst->r[VR_q];
    s->arg[PLANT_DERIVATIVES_IN_Gamma] = &inst->r[VR_Gamma];
    s->arg[PLANT_DERIVATIVES_IN_delta] = &inst->r[VR_delta];
    s->arg[PLANT_DERIVATIVES_IN_p] = &inst->r[VR_m_q];
    s->arg[PLANT_DERIVATIVES_IN_env] = env;
    s->arg[PLANT_DERIVATIVES_IN_contact] = contact;
    s->res[PLANT_DERIVATIVES_OUT_xdot] = xdot;
    plant_derivatives(s->arg, s->res, s->iw, s->w, 0);
    for (int i = 0; i < N_X; i++) {
        if (!isfinite(xdot[i])) {
            /* A singular attitude (theta = +-pi/2) or a state beyond the model: the importer
               may retry with a shorter step (fmi2Discard, FMI 2.0 section 2.1.3). */
            log_error(inst, "%s: the derivative of %s is %g at t = %.17g (a singular attitude "
                            "or a state beyond the model's range)",
                      function, model_info.reals[VR_q + i].name, xdot[i], inst->time);
            return 0;
        }
    }
    return 1;
}

static fmi2Status derivatives(ModelInstance *inst)
{
    double env[N_ENV], contact, xdot[N_X];
    if (!state_derivative(inst, "fmi2GetDerivatives", env, &contact, xdot)) return fmi2Discard;
    memcpy(&inst->r[VR_qdd], &xdot[N_q], N_qdd * sizeof(double));
    return fmi2OK;
}

static fmi2Status event_indicators(ModelInstance *inst, double z[])
{
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    double env[N_ENV];
    environment(inst, env);
    s->arg[PLANT_EVENT_INDICATORS_IN_x] = &inst->r[VR_q];
    s->arg[PLANT_EVENT_INDICATORS_IN_env] = env;
    s->res[PLANT_EVENT_INDICATORS_OUT_z] = z;
    plant_event_indicators(s->arg, s->res, s->iw, s->w, 0);
    return fmi2OK;
}

/* Is vr one of the n variables from first on? (Unsigned: a vr below first wraps to a large value.) */
static int in_block(fmi2ValueReference vr, fmi2ValueReference first, fmi2ValueReference n)
{
    return (fmi2ValueReference)(vr - first) < n;
}

/* fmi2GetDirectionalDerivative (Model Exchange): the unknowns are derivatives (qd as der(q),
   qdd) and outputs (q, qd, p_ee), the knowns states (q, qd) and inputs (Gamma, delta). One
   forward sweep of the generated plant_derivatives_fwd gives d xdot for the one seed a call
   carries (see cosim.laws.sample_forward for why forward mode), plant_end_effector_fwd d p_ee
   when asked for; the states as outputs move with their own seeds. */
static fmi2Status directional_derivative(ModelInstance *inst, const fmi2ValueReference unknown[],
                                         size_t n_unknown, const fmi2ValueReference known[],
                                         size_t n_known, const double seed[], double derivative[])
{
    const char *function = "fmi2GetDirectionalDerivative";
    Scratch *s = &((PlantScratch *)inst->scratch)->call;
    /* The seeds in the order x, Gamma, delta, then the model parameters and the environment;
       the knowns are states and inputs, in initialization mode also parameters (the wrapper
       checked): there the state is (q0, qd0), so their seeds are the state's. Every seed is
       read before a result is written; h_int does not enter Model Exchange (its seed is 0). */
    double d_known[N_X + N_Gamma + N_delta] = {0}, d_p[N_MODEL_P] = {0}, d_env[N_ENV] = {0};
    for (size_t j = 0; j < n_known; j++) {
        fmi2ValueReference vr = known[j];
        if (in_block(vr, VR_q, N_X)) d_known[vr - VR_q] += seed[j];
        else if (in_block(vr, VR_q0, N_X)) d_known[vr - VR_q0] += seed[j];
        else if (in_block(vr, VR_Gamma, N_Gamma)) d_known[N_X + vr - VR_Gamma] = seed[j];
        else if (in_block(vr, VR_delta, N_delta)) d_known[N_X + N_Gamma + vr - VR_delta] = seed[j];
        else if (in_block(vr, VR_m_q, N_MODEL_P)) d_p[vr - VR_m_q] = seed[j];
        else if (vr == VR_k_ground) d_env[1] = seed[j];
        else if (vr == VR_c_ground) d_env[2] = seed[j];
        else if (in_block(vr, VR_joint_friction, N_joint_friction))
            d_env[3 + vr - VR_joint_friction] = seed[j];
    }
    if (inst->state == STATE_INITIALIZATION) {   /* the initial state, as fmi2GetReal */
        fmi2Status status = initialize(inst);
        if (status > fmi2Warning) return status;
    }
    double env[N_ENV], contact, xdot[N_X], d_xdot[N_X], p_ee[N_p_ee], d_p_ee[N_p_ee];
    if (!state_derivative(inst, function, env, &contact, xdot)) return fmi2Discard;
    /* The nominal inputs stay where state_derivative put them (the same indexes). */
    s->arg[PLANT_DERIVATIVES_FWD_IN_out_xdot] = xdot;
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_x] = &d_known[0];
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_Gamma] = &d_known[N_X];
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_delta] = &d_known[N_X + N_Gamma];
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_p] = d_p;
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_env] = d_env;
    s->arg[PLANT_DERIVATIVES_FWD_IN_fwd_contact] = NULL;   /* a discrete state: no seed */
    s->res[PLANT_DERIVATIVES_FWD_OUT_fwd_xdot] = d_xdot;
    plant_derivatives_fwd(s->arg, s->res, s->iw, s->w, 0);
    int wants_p_ee = 0;
    for (size_t i = 0; i < n_unknown; i++) wants_p_ee |= in_block(unknown[i], VR_p_ee, N_p_ee);
    if (wants_p_ee) {
        compute_end_effector(inst);
        memcpy(p_ee, &inst->r[VR_p_ee], sizeof p_ee);
        s->arg[PLANT_END_EFFECTOR_FWD_IN_q] = &inst->r[VR_q];
        s->arg[PLANT_END_EFFECTOR_FWD_IN_p] = &inst->r[VR_m_q];
        s->arg[PLANT_END_EFFECTOR_FWD_IN_out_p_ee] = p_ee;
        s->arg[PLANT_END_EFFECTOR_FWD_IN_fwd_q] = &d_known[0];
        s->arg[PLANT_END_EFFECTOR_FWD_IN_fwd_p] = d_p;
        s->res[PLANT_END_EFFECTOR_FWD_OUT_fwd_p_ee] = d_p_ee;
        plant_end_effector_fwd(s->arg, s->res, s->iw, s->w, 0);
    }
    for (int i = 0; i < N_X; i++) {
        if (!isfinite(d_xdot[i])) {
            log_error(inst, "%s: the derivative of der(%s) is %g at t = %.17g (a singular "
                            "attitude or a state beyond the model's range)",
                      function, model_info.reals[VR_q + i].name, d_xdot[i], inst->time);
            return fmi2Discard;
        }
    }
    for (size_t i = 0; i < n_unknown; i++) {
        fmi2ValueReference vr = unknown[i];
        if (in_block(vr, VR_q, N_q)) derivative[i] = d_known[vr - VR_q];      /* q itself */
        else if (in_block(vr, VR_qd, N_qd)) derivative[i] = d_xdot[vr - VR_qd];   /* = its seed */
        else if (in_block(vr, VR_qdd, N_qdd)) derivative[i] = d_xdot[N_q + vr - VR_qdd];
        else derivative[i] = d_p_ee[vr - VR_p_ee];
    }
    return fmi2OK;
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
    .directional_derivative = directional_derivative,
    .directional_derivative_in = INTERFACE_MODEL_EXCHANGE,
    .n_states = N_STATES,
    .states_vr = VR_STATES,
    .derivative_vr = model_derivatives,
    .n_event_indicators = N_EVENT_INDICATORS,
    .derivatives = derivatives,
    .event_indicators = event_indicators,
    .update_discrete = update_discrete,
    .invalid_internal = invalid_internal,
};
