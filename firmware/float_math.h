/* Included ahead of CasADi's generated C (casadi_real = float): its calls to the double
 * functions of <math.h> become their float versions, so the laws run on the FPU with no
 * double arithmetic (the build checks the ELF for software double routines). */
#ifndef FLOAT_MATH_H
#define FLOAT_MATH_H
#include <math.h>
#define sin(x) sinf(x)
#define cos(x) cosf(x)
#define tan(x) tanf(x)
#define sqrt(x) sqrtf(x)
#define fabs(x) fabsf(x)
#define ceil(x) ceilf(x)
#define floor(x) floorf(x)
#define fmax(x, y) fmaxf(x, y)
#define fmin(x, y) fminf(x, y)
#endif
