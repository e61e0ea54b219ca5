/* The paper's loop, mission -> controller -> plant, lock-step at Ts, over instances a harness
 * made (linked-in sources or loaded binaries alike). */
#ifndef LOCKSTEP_H
#define LOCKSTEP_H

#include <stdio.h>

#include "fmu_table.h"

/* The value references of the arrays the loop moves, each contiguous from its first. */
typedef struct {
    fmi2ValueReference plant_x[18], plant_gamma[7], plant_delta[9], plant_q0[9], ctrl_in[39],
        ctrl_gamma[7], mission_ref[21], mission_delta[9];
} LoopRefs;

/* The eight first value references, in the order of LoopRefs, from argv[0..7]. */
void loop_refs(char **argv, LoopRefs *refs);

/* Initialize mission, controller and plant (the plant with q0), then fly `samples` samples of
 * Ts. After each sample one row to `out`: t, the plant's q and qd, the controller's Gamma and
 * the mission's q_r, qd_r, qdd_r (47 numbers, %.17g, separated by `sep`). 0, or the exit code
 * of the first failed call (4: initialization, 5: get/set, 6: fmi2DoStep). */
int fly_lockstep(const FmuApi *apis[3], fmi2Component insts[3], const LoopRefs *refs,
                 const double q0[9], double Ts, long samples, FILE *out, char sep);

/* An fmi2CallbackLogger that prints each message to stderr, "[instance status category] text". */
void stderr_logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...);

/* The column names of those rows, separated by `sep`, with a newline. */
void lockstep_header(FILE *out, char sep);

#endif
