/* The reference's quintic, evaluated as the mission FMU does (fmu/mission/mission_model.c):
 * Horner for the value and both derivatives at once. The time since the quintic's origin is
 * formed from the sample count since the stretch began, not from an absolute time, which in
 * float32 would be 8 us coarse at 120 s. */
#include "reference.h"

void reference_at(const Reference *r, float k, float Ts, float *value, float *rate, float *acceleration)
{
    float dt = r->dt0 + (k - r->k0) * Ts;
    for (int j = 0; j < PIL_CHANNELS; j++) {
        const float *c = &r->coef[j * PIL_ORDER];
        float v = 0.0f, d1 = 0.0f, d2 = 0.0f;
        for (int i = 0; i < PIL_ORDER; i++) {
            d2 = d2 * dt + 2.0f * d1;
            d1 = d1 * dt + v;
            v = v * dt + c[i];
        }
        value[j] = v;
        rate[j] = d1;
        acceleration[j] = d2;
    }
}
