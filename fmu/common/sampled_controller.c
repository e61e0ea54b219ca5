#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sampled_controller.h"

#define N_MEASURED (N_q + N_qd + N_q_r + N_qd_r + N_qdd_r)
/* compute_sample sets these many arguments and results (the build checks their names). */
STATIC_CHECK(sample_inputs_all_set, SAMPLE_N_IN == 11);
STATIC_CHECK(sample_outputs_all_set, SAMPLE_N_OUT == 3);
/* directional_derivative sets these many arguments and results of the forward derivative. */
STATIC_CHECK(forward_inputs_all_set, SAMPLE_FWD_N_IN == 25);
STATIC_CHECK(forward_outputs_all_set, SAMPLE_FWD_N_OUT == 3);

/* Sample k is at start + k Ts: from its whole index, so that no sum of steps drifts off it. */
static double sample_time(const ModelInstance *inst, double k)
{
    return inst->start_time + k * inst->r[VR_Ts];
}

/* "The same instant" for sample instants: round-off, below a fraction of Ts and of the steps. */
static double sample_tolerance(const ModelInstance *inst, double t, double step)
{
    return time_tolerance(t, fmin(inst->r[VR_Ts], step));
}

/* Is the current time the next sample instant (one not yet committed)? */
static int sample_due(const ModelInstance *inst)
{
    return fabs(inst->time - sample_time(inst, inst->internal[CTRL_N_SAMPLES])) <=
           sample_tolerance(inst, inst->time, inst->last_step);
}

/* The sample function's inputs, as the next uncommitted sample reads them: the current
   inputs, and the integral state and error of the last committed sample (*first: none yet).
   The forward derivative takes the same inputs, at the same indexes (the build checks it). */
STATIC_CHECK(forward_takes_the_sample_inputs_first,
             SAMPLE_FWD_IN_q == SAMPLE_IN_q && SAMPLE_FWD_IN_qd == SAMPLE_IN_qd &&
             SAMPLE_FWD_IN_q_r == SAMPLE_IN_q_r && SAMPLE_FWD_IN_qd_r == SAMPLE_IN_qd_r &&
             SAMPLE_FWD_IN_qdd_r == SAMPLE_IN_qdd_r && SAMPLE_FWD_IN_int_prev == SAMPLE_IN_int_prev &&
             SAMPLE_FWD_IN_e_prev == SAMPLE_IN_e_prev && SAMPLE_FWD_IN_first == SAMPLE_IN_first &&
             SAMPLE_FWD_IN_Ts == SAMPLE_IN_Ts && SAMPLE_FWD_IN_p == SAMPLE_IN_p &&
             SAMPLE_FWD_IN_tuning == SAMPLE_IN_tuning);

static void set_sample_inputs(ModelInstance *inst, Scratch *s, double *first)
{
    *first = inst->internal[CTRL_N_SAMPLES] == 0 ? 1.0 : 0.0;
    s->arg[SAMPLE_IN_q] = &inst->r[VR_q];
    s->arg[SAMPLE_IN_qd] = &inst->r[VR_qd];
    s->arg[SAMPLE_IN_q_r] = &inst->r[VR_q_r];
    s->arg[SAMPLE_IN_qd_r] = &inst->r[VR_qd_r];
    s->arg[SAMPLE_IN_qdd_r] = &inst->r[VR_qdd_r];
    s->arg[SAMPLE_IN_int_prev] = &inst->internal[CTRL_INT];
    s->arg[SAMPLE_IN_e_prev] = &inst->internal[CTRL_E_PREV];
    s->arg[SAMPLE_IN_first] = first;
    s->arg[SAMPLE_IN_Ts] = &inst->r[VR_Ts];
    s->arg[SAMPLE_IN_p] = &inst->r[VR_m_q];
    s->arg[SAMPLE_IN_tuning] = &inst->r[controller_law.tuning_vr];
}

static fmi2Status compute_sample(ModelInstance *inst, const char *function)
{
    Scratch *s = inst->scratch;
    double first;
    double gamma[N_Gamma], e[N_e];
    /* Inputs are checked when set; this guards a state restored from elsewhere. */
    if (!check_finite(inst, function, &inst->r[VR_q], N_MEASURED, VR_q)) return fmi2Error;
    set_sample_inputs(inst, s, &first);
    s->res[SAMPLE_OUT_Gamma] = gamma;
    s->res[SAMPLE_OUT_e] = e;
    s->res[SAMPLE_OUT_int] = &inst->internal[CTRL_INT_NEXT];
    controller_law.sample(s->arg, s->res, s->iw, s->w, 0);
    for (int i = 0; i < N_Gamma; i++) {
        if (!isfinite(gamma[i])) {
            log_error(inst, "%s: the law gave %s = %g at t = %.17g (singular model or state); "
                            "output held at %g", function, model_info.reals[VR_Gamma + i].name,
                      gamma[i], inst->time, inst->r[VR_Gamma + i]);
            return fmi2Error;
        }
    }
    memcpy(&inst->r[VR_Gamma], gamma, sizeof gamma);
    memcpy(&inst->r[VR_e], e, sizeof e);
    return fmi2OK;
}

static fmi2Status initialize(ModelInstance *inst)
{
    memset(inst->internal, 0, CTRL_N_INTERNAL * sizeof(double));
    return controller_law.prepare(inst, "fmi2ExitInitializationMode");
}

static fmi2Status update_outputs(ModelInstance *inst)
{
    if (inst->state == STATE_INITIALIZATION) {
        fmi2Status status = controller_law.prepare(inst, "fmi2GetReal");
        if (status > fmi2Warning) return status;
    }
    return sample_due(inst) ? compute_sample(inst, "fmi2GetReal") : fmi2OK;
}

/* fmi2GetDirectionalDerivative: the derivative of the command of the next uncommitted sample
   (the one at the current time if it is a sample instant, else the next one) with respect to
   the inputs held until it, at the current inputs and the integral state it will start from
   (docs/interfaces.md#directional-derivatives). At a sample instant that is the derivative of
   Gamma and e as fmi2GetReal returns them; between samples the held outputs do not move with
   the inputs, and this is the feedthrough they will have at the next sample. The integral is
   part of it: int_k = int_{k-1} + Ts/2 (e_k + e_{k-1}) moves with q and q_r (from the second
   sample on; the first sample's integral is 0).

   One forward sweep of the generated <law>_sample_fwd per call: see cosim.laws.sample_forward
   for why forward mode. Its nominal outputs are computed first (the sweep may read them). */
/* Is vr one of the n variables from first on? (Unsigned: a vr below first wraps to a large value.) */
static int in_block(fmi2ValueReference vr, fmi2ValueReference first, fmi2ValueReference n)
{
    return (fmi2ValueReference)(vr - first) < n;
}

static fmi2Status directional_derivative(ModelInstance *inst, const fmi2ValueReference unknown[],
                                         size_t n_unknown, const fmi2ValueReference known[],
                                         size_t n_known, const double seed[], double derivative[])
{
    const char *function = "fmi2GetDirectionalDerivative";
    Scratch *s = inst->scratch;
    /* The seeds by value reference: the sweep reads its inputs' seeds (q .. qdd_r, Ts, the
       model parameters, the tuning vector) where the variables are. In initialization mode a
       known may be a parameter (the wrapper checked), else it is an input. */
    double first, d_r[N_REAL] = {0};
    double gamma[N_Gamma], e[N_e], integral[N_e], d_gamma[N_Gamma], d_e[N_e];
    for (size_t j = 0; j < n_known; j++) {   /* every seed is read before a result is written */
        if (!in_block(known[j], VR_q, N_MEASURED) &&
            model_info.reals[known[j]].causality != CAUSALITY_PARAMETER) {
            log_error(inst, "%s: %s is not one of the law's inputs q, qd, q_r, qd_r, qdd_r",
                      function, model_info.reals[known[j]].name);
            return fmi2Error;
        }
        d_r[known[j]] = seed[j];
    }
    for (size_t i = 0; i < n_unknown; i++) {
        if (!in_block(unknown[i], VR_Gamma, N_Gamma) && !in_block(unknown[i], VR_e, N_e)) {
            log_error(inst, "%s: %s is not one of the law's outputs Gamma, e", function,
                      model_info.reals[unknown[i]].name);
            return fmi2Error;
        }
    }
    if (inst->state == STATE_INITIALIZATION) {   /* the calculated parameters, as fmi2GetReal */
        fmi2Status status = controller_law.prepare(inst, function);
        if (status > fmi2Warning) return status;
        if (controller_law.calculated_seeds) controller_law.calculated_seeds(inst, d_r);
    }
    if (!check_finite(inst, function, &inst->r[VR_q], N_MEASURED, VR_q)) return fmi2Error;
    set_sample_inputs(inst, s, &first);
    s->res[SAMPLE_OUT_Gamma] = gamma;
    s->res[SAMPLE_OUT_e] = e;
    s->res[SAMPLE_OUT_int] = integral;
    controller_law.sample(s->arg, s->res, s->iw, s->w, 0);
    /* The sample's inputs stay where set_sample_inputs put them (the same indexes). */
    s->arg[SAMPLE_FWD_IN_out_Gamma] = gamma;
    s->arg[SAMPLE_FWD_IN_out_e] = e;
    s->arg[SAMPLE_FWD_IN_out_int] = integral;
    s->arg[SAMPLE_FWD_IN_fwd_q] = &d_r[VR_q];
    s->arg[SAMPLE_FWD_IN_fwd_qd] = &d_r[VR_qd];
    s->arg[SAMPLE_FWD_IN_fwd_q_r] = &d_r[VR_q_r];
    s->arg[SAMPLE_FWD_IN_fwd_qd_r] = &d_r[VR_qd_r];
    s->arg[SAMPLE_FWD_IN_fwd_qdd_r] = &d_r[VR_qdd_r];
    /* NULL seeds are zero (CasADi's convention): the integral state is not a known. A NULL
       result is not computed. */
    s->arg[SAMPLE_FWD_IN_fwd_int_prev] = NULL;
    s->arg[SAMPLE_FWD_IN_fwd_e_prev] = NULL;
    s->arg[SAMPLE_FWD_IN_fwd_first] = NULL;
    s->arg[SAMPLE_FWD_IN_fwd_Ts] = &d_r[VR_Ts];
    s->arg[SAMPLE_FWD_IN_fwd_p] = &d_r[VR_m_q];
    s->arg[SAMPLE_FWD_IN_fwd_tuning] = &d_r[controller_law.tuning_vr];
    s->res[SAMPLE_FWD_OUT_fwd_Gamma] = d_gamma;
    s->res[SAMPLE_FWD_OUT_fwd_e] = d_e;
    s->res[SAMPLE_FWD_OUT_fwd_int] = NULL;
    SAMPLE_FWD_FUNCTION(s->arg, s->res, s->iw, s->w, 0);
    for (int i = 0; i < N_Gamma; i++) {
        if (!isfinite(gamma[i]) || !isfinite(d_gamma[i])) {
            log_error(inst, "%s: the law gave %s = %g, derivative %g at t = %.17g (singular model "
                            "or state)", function, model_info.reals[VR_Gamma + i].name, gamma[i],
                      d_gamma[i], inst->time);
            return fmi2Error;
        }
    }
    for (size_t i = 0; i < n_unknown; i++)
        derivative[i] = in_block(unknown[i], VR_Gamma, N_Gamma) ? d_gamma[unknown[i] - VR_Gamma]
                                                                 : d_e[unknown[i] - VR_e];
    return fmi2OK;
}

/* A step may cross sample instants (FMI allows any step; the Compliance Checker's default is
   stop time / 500): one sample takes 2 to 7 us, so with this bound a call returns within about
   a second (400 s of model time at the default Ts, 0.1 s at the smallest). */
#define MAX_SAMPLES_PER_CALL 100000.0
#define NOTICE_SEVERAL_SAMPLES 1u

/* Advance by h, committing each sample instant in [time, time + h) in turn: the one at the
   current time from the inputs set for it, later ones with the same inputs held. Steps of Ts
   or shorter (the master's lock-step) commit at most the first. */
static fmi2Status do_step(ModelInstance *inst, double h)
{
    double Ts = inst->r[VR_Ts], start = inst->time, end = inst->time + h;
    if (too_short_at(end, Ts)) {
        log_error(inst, "fmi2DoStep: Ts = %g is too short to be resolved at t = %.17g (a double "
                        "there is %g s apart); use a longer Ts or a start time nearer 0", Ts, end,
                  nextafter(fabs(end), INFINITY) - fabs(end));
        return fmi2Error;
    }
    /* The samples k .. k_end - 1 fall in [time, end): counted by index, not by summed times. */
    double k = inst->internal[CTRL_N_SAMPLES];
    double k_end = fmax(k, ceil((end - sample_tolerance(inst, end, h) - inst->start_time) / Ts));
    double count = k_end - k;
    if (count > MAX_SAMPLES_PER_CALL) {
        log_error(inst, "fmi2DoStep: communicationStepSize = %.17g spans %g samples of Ts = %g, "
                        "more than the %g one call may take (so that a call returns within "
                        "about a second); use shorter communication steps", h, count, Ts,
                  MAX_SAMPLES_PER_CALL);
        return fmi2Error;
    }
    if (count > 1 && (inst->log_categories & LOG_EVENTS) &&
        !(inst->notices_logged & NOTICE_SEVERAL_SAMPLES)) {
        inst->notices_logged |= NOTICE_SEVERAL_SAMPLES;
        log_event(inst, "fmi2DoStep: communicationStepSize = %g spans %g samples of Ts = %g from "
                        "t = %.17g: the inputs are held for all of them (noted once per instance)",
                  h, count, Ts, start);
    }
    for (; inst->internal[CTRL_N_SAMPLES] < k_end; inst->internal[CTRL_N_SAMPLES] += 1) {
        if (!sample_due(inst)) {   /* an instant inside the step */
            inst->time = sample_time(inst, inst->internal[CTRL_N_SAMPLES]);
            inst->outputs_dirty = 1;
        }
        /* Commit the sample at this instant (computed already if its outputs were read). */
        if (inst->outputs_dirty) {
            /* On failure the time stays at this sample, the samples before it committed. */
            fmi2Status status = compute_sample(inst, "fmi2DoStep");
            if (status > fmi2Warning) return status;
            inst->outputs_dirty = 0;
        }
        memcpy(&inst->internal[CTRL_INT], &inst->internal[CTRL_INT_NEXT], N_e * sizeof(double));
        memcpy(&inst->internal[CTRL_E_PREV], &inst->r[VR_e], N_e * sizeof(double));
    }
    inst->time = end;
    return fmi2OK;
}

/* A saved sample counter must be a whole number, the next sample within one period of the
   state's time either way (as a step leaves it): a counter far behind would make the next step
   catch up on every sample in between, one far ahead hold the output for as long. */
static int invalid_internal(const unsigned char *reals, const unsigned char *internal,
                            double start_time, double time, char *why, size_t size)
{
    double k = stored_double(internal, CTRL_N_SAMPLES), Ts = stored_double(reals, VR_Ts);
    double periods = (time - start_time) / Ts;   /* the state's time, in sample periods */
    if (k == floor(k) && k >= 0 && fabs(k - periods) <= 1 + 1e-6) return 0;
    snprintf(why, size, "sample counter %.17g at %.17g sampling periods Ts = %g from its start: "
                        "not a whole number within one of that", k, periods, Ts);
    return 1;
}

const ModelInfo model_info = {
    .identifier = MODEL_IDENTIFIER,
    .guid = MODEL_GUID,
    .n_real = N_REAL,
    .n_boolean = N_BOOLEAN,
    .n_internal = CTRL_N_INTERNAL,
    .reals = model_reals,
    .booleans = model_booleans,
    .scratch_bytes = sizeof(Scratch),
    .initialize = initialize,
    .update_outputs = update_outputs,
    .do_step = do_step,
    .directional_derivative = directional_derivative,
    .directional_derivative_in = INTERFACE_CO_SIMULATION,
    .invalid_internal = invalid_internal,
};
