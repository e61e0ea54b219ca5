/* The master's loop in C: the same algorithm as run_loop's sample loop in cosim/loop/master.py,
 * call for call and value for value, so both give bit-identical records (the suite checks it).
 * One call flies a block of samples into the loop's record (cosim/loop/record.py) through the
 * FMUs' own fmi2 functions; Python keeps what it does once per block: the record's hand-on to
 * the observers, the references, the progress bar, and the wording of every outcome.
 *
 * Per sample (docs/link.md#the-loop): the disturbance at its breakpoints, the plant's outputs,
 * the divergence check every check_every samples, the measurement up the link, the controller's
 * inputs and outputs, the command down the link, free-running its arrival, then the controller's
 * and the plant's steps to the next sample, the plant's stopping where the disturbance changes
 * or a command arrives. A fault-free link is the codec's link_transfer; a faulty one calls back
 * into the link model in Python, whose random faults stay the reference's own. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "link_codec.h"
#include "native_loop.h"

#ifdef __GNUC__
#define EXPORT __attribute__((visibility("default")))
#else
#define EXPORT
#endif

size_t link_transfer(uint8_t type, const double *values, size_t n, uint8_t *frame, double *received,
                     uint64_t counters[3]);

#define STATE_FRAME 0x01
#define COMMAND_FRAME 0x02
#define UP 0
#define DOWN 1

static int fmu_failed(struct native_flight *f, int64_t fmu, int64_t call, int status)
{
    f->error_fmu = fmu;
    f->error_call = call;
    f->error_status = status;
    return NATIVE_FMU_ERROR;
}

/* The plant's disturbance input from this breakpoint on. */
static int disturbance_at(struct native_flight *f)
{
    int status = f->plant.set_real(f->plant.component, f->plant_delta_vr, (size_t)f->n_delta,
                                   f->breakpoint_values + f->bp * f->n_delta);
    if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_SET_REAL, status);
    f->bp += 1;
    f->next_bp = f->bp < f->n_breakpoints ? f->breakpoint_ticks[f->bp] : f->n_stop + 1;
    return NATIVE_BLOCK_DONE;
}

/* Commands whose arrival tick has come, in the order they were sent, applied to the plant. */
static int arrivals_at(struct native_flight *f, int64_t tick)
{
    while (f->in_flight_count > 0 && f->in_flight_arrival[f->in_flight_head] <= tick) {
        memcpy(f->applied, f->in_flight_gamma[f->in_flight_head], sizeof f->applied);
        f->in_flight_head = (f->in_flight_head + 1) % NATIVE_MAX_IN_FLIGHT;
        f->in_flight_count -= 1;
        int status = f->plant.set_real(f->plant.component, f->plant_gamma_vr, NATIVE_N_GAMMA, f->applied);
        if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_SET_REAL, status);
    }
    return NATIVE_BLOCK_DONE;
}

static int64_t next_stop(const struct native_flight *f, int64_t end)
{
    int64_t stop = f->next_bp < end ? f->next_bp : end;
    if (f->in_flight_count > 0 && f->in_flight_arrival[f->in_flight_head] < stop)
        stop = f->in_flight_arrival[f->in_flight_head];
    return stop;
}

/* The plant from tick to end, stopping at each event inside (master.py's _advance). */
static int advance(struct native_flight *f, int64_t tick, int64_t end, double t)
{
    for (;;) {
        int64_t stop = next_stop(f, end);
        int status = stop - tick == f->n_ts
                         ? f->plant.do_step(f->plant.component, t, f->Ts, 1)
                         : f->plant.do_step(f->plant.component, (double)tick * f->h, (double)(stop - tick) * f->h, 1);
        if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_DO_STEP, status);
        tick = f->tick = f->plant_tick = stop;
        if (tick == end) return NATIVE_BLOCK_DONE;
        if (tick == f->next_bp && (status = disturbance_at(f)) != NATIVE_BLOCK_DONE) return status;
        if ((status = arrivals_at(f, tick)) != NATIVE_BLOCK_DONE) return status;
    }
}

/* Python's max over values in order: a later value replaces the one held only when greater. */
static double running_max(double held, double v) { return v > held ? v : held; }

/* Is the vehicle lost (master.py's _check)? x = q[0:6], position_ref = (x, y, z). */
static int lost_vehicle(const struct native_flight *f, const double *x, const double *position_ref)
{
    double tilt = running_max(fabs(x[0]), fabs(x[1]));
    double error = fabs(x[3] - position_ref[0]);
    error = running_max(error, fabs(x[4] - position_ref[1]));
    error = running_max(error, fabs(x[5] - position_ref[2]));
    return tilt > f->max_tilt || error > f->max_position_error;
}

/* One frame each way's channel; returns the bytes sent, or -1 with status set. */
static int64_t send(struct native_flight *f, int direction, const double *source, double *destination, int *status)
{
    if (f->faulty) {
        int64_t n = f->send(direction, (void *)source, destination);
        if (n < 0) *status = NATIVE_CALLBACK_ERROR;
        return n;
    }
    uint64_t *counters = direction == UP ? f->up_counters : f->down_counters;
    int64_t *first_good = direction == UP ? &f->up_first_good : &f->down_first_good;
    size_t n = link_transfer(direction == UP ? STATE_FRAME : COMMAND_FRAME, source,
                             (size_t)(direction == UP ? f->n_up : f->n_down),
                             direction == UP ? f->up_frame : f->down_frame, destination, counters);
    if (n == 0) {
        *status = NATIVE_LINK_ERROR;
        return -1;
    }
    if (*first_good < 0) *first_good = (int64_t)counters[0] - 1;
    return (int64_t)n;
}

/* What the sensors read of the row's q, qd (sensor.py's Sensor.measure): the true value plus
 * the block's noise, rounded half to even to the resolution; written at off_sensed. */
static const double *sense(const struct native_flight *f, double *row)
{
    if (!f->sensed) return row;
    const double *noise = f->noise + (f->sample - f->noise_first) * f->n_up;
    double *out = row + f->off_sensed;
    for (int64_t k = 0; k < f->n_up; k++) {
        double v = row[k] + noise[k];
        out[k] = f->resolution[k] > 0 ? f->resolution[k] * rint(v / f->resolution[k]) : v;
    }
    return out;
}

static int fly_sample(struct native_flight *f, double *row)
{
    int64_t sample = f->sample, tick = f->tick = f->plant_tick = sample * f->n_ts;
    int status;
    if (tick == f->next_bp && (status = disturbance_at(f)) != NATIVE_BLOCK_DONE) return status;
    /* -- the exchange at the sampling instant -- */
    status = f->plant.get_real(f->plant.component, f->plant_out_vr, (size_t)f->n_plant_out, row);
    if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_GET_REAL, status);
    const double *measurement = sense(f, row);
    if (sample % f->check_every == 0 && lost_vehicle(f, row, row + f->off_refs + 1)) return NATIVE_CHECK_FAILED;
    status = NATIVE_BLOCK_DONE;
    int64_t up = send(f, UP, measurement, row + f->off_measured, &status);
    if (up < 0) return status;
    if (f->exchange) {
        if (f->exchange(row) < 0) return NATIVE_CALLBACK_ERROR;
    } else {
        status = f->controller.set_real(f->controller.component, f->ctrl_in_vr, (size_t)f->n_ctrl_in,
                                        row + f->off_ctrl_in);
        if (status > 1) return fmu_failed(f, NATIVE_CONTROLLER, NATIVE_SET_REAL, status);
        status = f->controller.get_real(f->controller.component, f->ctrl_out_vr, (size_t)f->n_ctrl_out,
                                        row + f->off_ctrl_out);
        if (status > 1) return fmu_failed(f, NATIVE_CONTROLLER, NATIVE_GET_REAL, status);
    }
    status = NATIVE_BLOCK_DONE;
    int64_t down = send(f, DOWN, row + f->off_ctrl_out, row + f->off_received, &status);
    if (down < 0) return status;
    if (f->free_running) {   /* the frames actually sent, escapes included, in whole ticks */
        int64_t bytes = up + down;
        int64_t delay = f->delay_ticks[bytes < f->n_delay ? bytes : f->n_delay - 1];
        if (delay > f->max_delay) f->max_delay = delay;
        if (f->in_flight_count == NATIVE_MAX_IN_FLIGHT) return NATIVE_TOO_MANY_IN_FLIGHT;
        int64_t slot = (f->in_flight_head + f->in_flight_count) % NATIVE_MAX_IN_FLIGHT;
        f->in_flight_arrival[slot] = tick + delay;
        memcpy(f->in_flight_gamma[slot], row + f->off_received, sizeof f->applied);
        f->in_flight_count += 1;
        if ((status = arrivals_at(f, tick)) != NATIVE_BLOCK_DONE) return status;
        memcpy(row + f->off_applied, f->applied, sizeof f->applied);
    }
    f->completed = sample + 1;
    if (f->faulty) {
        int64_t lost = f->lost();
        if (lost < 0) return NATIVE_CALLBACK_ERROR;
        if (lost) return NATIVE_LINK_LOST;
    }
    int64_t end = tick + f->n_ts < f->n_stop ? tick + f->n_ts : f->n_stop;
    if (end == tick) return NATIVE_FINISHED;
    /* -- the controller holds its command; the plant runs to the next sample -- */
    if (!f->free_running) {   /* lock-step: the command applies from its sampling instant */
        status = f->plant.set_real(f->plant.component, f->plant_gamma_vr, NATIVE_N_GAMMA, row + f->off_received);
        if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_SET_REAL, status);
    }
    double t = (double)tick * f->h;
    status = f->controller.do_step(f->controller.component, t, f->Ts, 1);
    if (status > 1) return fmu_failed(f, NATIVE_CONTROLLER, NATIVE_DO_STEP, status);
    if (end - tick == f->n_ts && f->next_bp >= end && f->in_flight_count == 0) {   /* the common case */
        status = f->plant.do_step(f->plant.component, t, f->Ts, 1);
        if (status > 1) return fmu_failed(f, NATIVE_PLANT, NATIVE_DO_STEP, status);
        f->tick = f->plant_tick = end;
        return NATIVE_BLOCK_DONE;
    }
    return advance(f, tick, end, t);
}

/* Fly samples f->sample .. stop - 1; sample k's row is record + (k - first) * row_width. */
EXPORT int native_fly(struct native_flight *f, double *record, int64_t first, int64_t stop)
{
    while (f->sample < stop) {
        int status = fly_sample(f, record + (f->sample - first) * f->row_width);
        if (status != NATIVE_BLOCK_DONE) return status;
        f->sample += 1;
    }
    return NATIVE_BLOCK_DONE;
}

/* Each field's kind, as the Python mirror says it: an integer or floating-point scalar, or an
 * array of them, told apart by what the field (or its first element) keeps of 0.5 (computed,
 * so a changed type shows), a pointer (NULL assigned: anything else does not compile), or a
 * struct. */
#define AT(name) {#name, offsetof(struct native_flight, name), sizeof probe.name
#define SCALAR(name) AT(name), (probe.name = 0.5) != 0 ? NATIVE_FLOATING : NATIVE_INTEGER}
#define ARRAY(name, first) AT(name), (probe.first = 0.5) != 0 ? NATIVE_FLOATING_ARRAY : NATIVE_INTEGER_ARRAY}
#define POINTER(name) AT(name), ((void)(probe.name = NULL), NATIVE_POINTER)}
#define STRUCT(name) AT(name), NATIVE_STRUCT}
/* Every field's name, offset, size and kind, in declaration order, and the struct's size last
 * (named "sizeof"): the Python mirror checks its own against them. Returns how many it wrote
 * (at most n). */
EXPORT size_t native_flight_layout(struct native_field *out, size_t n)
{
    struct native_flight probe;
    memset(&probe, 0, sizeof probe);
    const struct native_field fields[] = {
        STRUCT(plant), STRUCT(controller), POINTER(plant_out_vr), POINTER(plant_gamma_vr), POINTER(plant_delta_vr),
        POINTER(ctrl_in_vr), POINTER(ctrl_out_vr), SCALAR(n_plant_out), SCALAR(n_delta), SCALAR(n_ctrl_in),
        SCALAR(n_ctrl_out), SCALAR(n_up), SCALAR(n_down), SCALAR(row_width), SCALAR(off_measured),
        SCALAR(off_refs), SCALAR(off_ctrl_in), SCALAR(off_ctrl_out), SCALAR(off_received), SCALAR(off_applied),
        SCALAR(h), SCALAR(Ts), SCALAR(max_tilt), SCALAR(max_position_error), SCALAR(n_ts), SCALAR(n_stop),
        SCALAR(n_samples), SCALAR(check_every), SCALAR(free_running), SCALAR(faulty), SCALAR(n_breakpoints),
        POINTER(breakpoint_ticks), POINTER(breakpoint_values), SCALAR(n_delay), POINTER(delay_ticks),
        POINTER(up_counters), POINTER(down_counters), POINTER(up_frame), POINTER(down_frame), POINTER(send),
        POINTER(lost), POINTER(exchange), SCALAR(sensed), SCALAR(off_sensed), SCALAR(noise_first),
        POINTER(noise), POINTER(resolution), SCALAR(sample), SCALAR(tick), SCALAR(plant_tick),
        SCALAR(completed), SCALAR(bp), SCALAR(next_bp), SCALAR(max_delay), SCALAR(up_first_good),
        SCALAR(down_first_good), SCALAR(in_flight_head), SCALAR(in_flight_count), ARRAY(in_flight_arrival, in_flight_arrival[0]),
        ARRAY(in_flight_gamma, in_flight_gamma[0][0]), ARRAY(applied, applied[0]), SCALAR(error_fmu), SCALAR(error_call), SCALAR(error_status),
        {"sizeof", sizeof(struct native_flight), sizeof(struct native_flight), NATIVE_STRUCT}};
    size_t count = sizeof fields / sizeof fields[0];
    if (count > n) count = n;
    memcpy(out, fields, count * sizeof fields[0]);
    return count;
}
