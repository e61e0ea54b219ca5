/* The libm functions the FMUs' code calls with floating-point results that can differ between
 * C libraries (sin, cos, tan, sqrt), on a fixed grid of arguments, printed as the bits of each
 * result: the same program built for each platform shows where their libm results differ.
 *
 * libm_values > values.txt   (one line per argument: x sin cos tan sqrt(|x|), as 16 hex digits) */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

static unsigned long long bits(double v)
{
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    return (unsigned long long)u;
}

int main(void)
{
    /* angles over [-2 pi, 2 pi] (the attitude, the joints and their sums), and small angles
       from 2^-3 down to 2^-52 of both signs (the near-level attitude a hover flies) */
    const long grid = 400000, small = 50000;   /* 50 binades of 1000 */
    for (long i = 0; i <= grid + 2 * small; i++) {
        volatile double x;    /* volatile: each value computed at run time, by the library */
        if (i <= grid) x = -2 * PI + 4 * PI * (double)i / (double)grid;
        else {
            long j = i - grid - 1;
            /* (1 + m/1000) 2^-e, m < 1000, e from 3 to 52: exact in every library */
            x = (j % 2 ? -1.0 : 1.0) * ldexp(1.0 + (double)(j / 2 % 1000) / 1000.0, -3 - (int)(j / 2000));
        }
        double v = x;
        printf("%016llx %016llx %016llx %016llx %016llx\n", bits(v), bits(sin(v)), bits(cos(v)),
               bits(tan(v)), bits(sqrt(fabs(v))));
    }
    return 0;
}
