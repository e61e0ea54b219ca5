/* The reference q_cr, q_cr', q_cr'' from the quintic the host sent for the current stretch. */
#ifndef REFERENCE_H
#define REFERENCE_H

#include "pil_protocol.h"

typedef struct {
    float k0;                                   /* first sample of the stretch */
    float dt0;                                  /* its time after the quintic's origin, s */
    float coef[PIL_CHANNELS * PIL_ORDER];       /* per channel, highest degree first */
} Reference;

/* The reference at sample k (Ts apart): value, rate, acceleration of each channel. */
void reference_at(const Reference *r, float k, float Ts, float *value, float *rate, float *acceleration);

#endif
