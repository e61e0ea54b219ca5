/* The master's loop in C (cosim/loop/native_loop.c): the flight's layout and state, shared
 * with its Python side (cosim/loop/native.py mirrors struct native_flight field by field and
 * checks every name, offset, size and kind against native_flight_layout at load). */
#ifndef NATIVE_LOOP_H
#define NATIVE_LOOP_H

#include <stddef.h>
#include <stdint.h>

/* The FMI 2.0 calls the loop makes, as the loaded binaries export them. */
typedef int (*native_do_step)(void *component, double t, double h, int no_set_prior);
typedef int (*native_set_real)(void *component, const unsigned *vr, size_t n, const double *values);
typedef int (*native_get_real)(void *component, const unsigned *vr, size_t n, double *values);
/* A faulty link's frame goes through the link model in Python: the values at source, what
 * the receiver holds lands at destination; returns the bytes sent, negative if it raised. */
typedef int64_t (*native_send)(int64_t direction, void *source, void *destination);
/* A faulty link: nonzero when it is lost, negative if it raised. */
typedef int64_t (*native_lost)(void);
/* A controller whose ports are kept in Python (a user's FMU that lacks optional variables):
 * its inputs set from, its outputs read into the sample's row; negative if it raised. */
typedef int64_t (*native_exchange)(void *row);

typedef struct {
    void *component;
    native_do_step do_step;
    native_set_real set_real;
    native_get_real get_real;
} native_fmu;

#define NATIVE_MAX_IN_FLIGHT 64   /* commands on the wire at once: a few at any delay the link allows */
#define NATIVE_N_GAMMA 7

/* Why native_fly returned. */
enum {
    NATIVE_BLOCK_DONE = 0,   /* the samples asked for are flown */
    NATIVE_FINISHED,         /* the stop time is reached */
    NATIVE_CHECK_FAILED,     /* the divergence check tripped on the sample's row */
    NATIVE_FMU_ERROR,        /* an FMU call returned Error or Fatal: error_fmu, error_call, error_status */
    NATIVE_LINK_LOST,        /* a faulty link is lost */
    NATIVE_CALLBACK_ERROR,   /* the link model in Python raised */
    NATIVE_TOO_MANY_IN_FLIGHT,
    NATIVE_LINK_ERROR        /* a fault-free frame could not be made or read */
};
enum { NATIVE_PLANT = 0, NATIVE_CONTROLLER = 1 };
enum { NATIVE_DO_STEP = 0, NATIVE_SET_REAL = 1, NATIVE_GET_REAL = 2 };

struct native_flight {
    /* -- set once by the master -- */
    native_fmu plant, controller;
    const unsigned *plant_out_vr, *plant_gamma_vr, *plant_delta_vr, *ctrl_in_vr, *ctrl_out_vr;
    int64_t n_plant_out, n_delta, n_ctrl_in, n_ctrl_out, n_up, n_down;
    int64_t row_width, off_measured, off_refs, off_ctrl_in, off_ctrl_out, off_received, off_applied;
    double h, Ts, max_tilt, max_position_error;
    int64_t n_ts, n_stop, n_samples, check_every, free_running, faulty;
    int64_t n_breakpoints;
    const int64_t *breakpoint_ticks;      /* ascending */
    const double *breakpoint_values;      /* n_breakpoints x n_delta: the disturbance from there on */
    int64_t n_delay;
    const int64_t *delay_ticks;           /* free-running: the command's delay in ticks by bytes up + down */
    uint64_t *up_counters, *down_counters;   /* frames, bytes, longest frame: the link's own */
    uint8_t *up_frame, *down_frame;
    native_send send;
    native_lost lost;
    native_exchange exchange;   /* NULL: the controller's ports are its own fmi2 calls */
    /* A sensor model (cosim/loop/sensor.py): the uplink sends q, qd plus the block's additive
       noise (n_up values per row, the row of the record's first sample first), rounded to each
       channel's resolution where it is positive, written at off_sensed. sensed = 0: q, qd as they are. */
    int64_t sensed, off_sensed, noise_first;
    const double *noise, *resolution;
    /* -- the flight's state, kept across calls -- */
    int64_t sample, tick, plant_tick, completed, bp, next_bp, max_delay;
    int64_t up_first_good, down_first_good;   /* index of the first good frame; -1: none yet */
    int64_t in_flight_head, in_flight_count;
    int64_t in_flight_arrival[NATIVE_MAX_IN_FLIGHT];
    double in_flight_gamma[NATIVE_MAX_IN_FLIGHT][NATIVE_N_GAMMA];
    double applied[NATIVE_N_GAMMA];
    /* -- why it stopped -- */
    int64_t error_fmu, error_call, error_status;
};

/* One field of struct native_flight as native_flight_layout describes it. */
enum native_field_kind {
    NATIVE_INTEGER, NATIVE_FLOATING, NATIVE_POINTER, NATIVE_STRUCT, NATIVE_INTEGER_ARRAY, NATIVE_FLOATING_ARRAY
};
struct native_field {
    const char *name;
    size_t offset, size;
    int64_t kind;
};

#endif
