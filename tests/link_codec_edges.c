/* The frame codec (cosim/link_codec.c) at its edges, in C, built with AddressSanitizer and
 * UndefinedBehaviorSanitizer by tests/test_link_codec_edges.py: every array is allocated at its
 * exact size, so a read or write one past it is a report. Checks the float API the firmware
 * calls (link_encode_float, link_decode_float, link_decode_any) and the host's (link_encode,
 * link_decode, link_transfer) at 0, 1 and LINK_MAX_VALUES values and one beyond, and the
 * reason given for each malformed frame. Prints one line per failed check; exit 1 if any. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "link_codec.h"

/* The host's API (left out of link_codec.h, which the firmware's build reads): as in link_codec.c. */
size_t link_encode(uint8_t type, const double *values, size_t n, uint8_t *out);
int link_decode(const uint8_t *frame, size_t len, uint8_t type, size_t n, double *values);
size_t link_transfer(uint8_t type, const double *values, size_t n, uint8_t *frame, double *received,
                     uint64_t counters[3]);

static int failures = 0;

#define CHECK(cond, ...) do { if (!(cond)) { failures++; printf("FAILED %s:%d: ", __FILE__, __LINE__); \
                                             printf(__VA_ARGS__); printf("\n"); } } while (0)

static float *values_of(size_t n)
{
    float *v = malloc(n ? n * sizeof *v : 1);
    for (size_t i = 0; i < n; i++) {
        unsigned char bytes[4] = {0x7E, 0x7D, (unsigned char)i, 0x40};   /* a flag and an escape in each */
        memcpy(&v[i], bytes, 4);
    }
    return v;
}

/* A frame whose body (type, payload, checksum) is written here by hand, checksum computed. */
static size_t frame_of_body(const uint8_t *payload, size_t n_bytes, uint8_t type, uint8_t *out)
{
    uint8_t *body = malloc(n_bytes + 3);
    body[0] = type;
    memcpy(body + 1, payload, n_bytes);
    unsigned sum = link_fletcher16(body, n_bytes + 1);
    body[n_bytes + 1] = (uint8_t)(sum >> 8);
    body[n_bytes + 2] = (uint8_t)(sum & 0xFF);
    size_t k = 0;
    out[k++] = LINK_FLAG;
    for (size_t i = 0; i < n_bytes + 3; i++) {
        if (body[i] == LINK_FLAG || body[i] == LINK_ESCAPE) {
            out[k++] = LINK_ESCAPE;
            out[k++] = body[i] ^ 0x20;
        } else {
            out[k++] = body[i];
        }
    }
    out[k++] = LINK_FLAG;
    free(body);
    return k;
}

static void round_trip(size_t n)
{
    float *v = values_of(n), *got = malloc(n ? n * sizeof *got : 1), *any = malloc(LINK_MAX_VALUES * sizeof *any);
    uint8_t *frame = malloc(LINK_MAX_FRAME);
    size_t len = link_encode_float(0x02, v, n, frame);
    CHECK(len > 0 && len <= LINK_MAX_FRAME, "n = %zu: link_encode_float gives %zu bytes", n, len);
    CHECK(link_decode_float(frame, len, 0x02, n, got) == LINK_OK, "n = %zu: its own frame not read back", n);
    CHECK(n == 0 || memcmp(v, got, n * sizeof *v) == 0, "n = %zu: values changed on the way", n);
    uint8_t type = 0;
    size_t m = 999;
    CHECK(link_decode_any(frame, len, &type, &m, any) == LINK_OK, "n = %zu: link_decode_any refuses it", n);
    CHECK(type == 0x02 && m == n, "n = %zu: link_decode_any reads type %u, %zu values", n, type, m);
    CHECK(n == 0 || memcmp(v, any, n * sizeof *v) == 0, "n = %zu: link_decode_any changes the values", n);

    double *d = malloc(n ? n * sizeof *d : 1), *back = malloc(n ? n * sizeof *back : 1);
    for (size_t i = 0; i < n; i++) d[i] = (double)v[i];
    uint8_t *frame2 = malloc(LINK_MAX_FRAME);
    uint64_t counters[3] = {5, 100, 3};
    size_t len2 = link_transfer(0x02, d, n, frame2, back, counters);
    CHECK(len2 == len && memcmp(frame, frame2, len) == 0, "n = %zu: link_transfer frames differently", n);
    CHECK(counters[0] == 6 && counters[1] == 100 + len && counters[2] == (len > 3 ? len : 3),
          "n = %zu: counters %llu %llu %llu after one frame of %zu bytes", n, (unsigned long long)counters[0],
          (unsigned long long)counters[1], (unsigned long long)counters[2], len);
    CHECK(n == 0 || memcmp(d, back, n * sizeof *d) == 0, "n = %zu: link_transfer changes the values", n);
    double none[1];
    size_t short_len = link_transfer(0x01, none, 0, frame2, none, counters);
    CHECK(short_len > 0 && counters[0] == 7 && counters[1] == 100 + len + short_len &&
          counters[2] == (len > short_len ? len : short_len), "n = %zu: a shorter frame after it: longest %llu", n,
          (unsigned long long)counters[2]);
    free(v); free(got); free(any); free(frame); free(d); free(back); free(frame2);
}

static void too_many(void)
{
    size_t n = LINK_MAX_VALUES + 1;
    float *v = values_of(n), *got = malloc(n * sizeof *got);
    double *d = calloc(n, sizeof *d), *back = calloc(n, sizeof *back);
    uint8_t *frame = calloc(LINK_MAX_FRAME + 16, 1);
    uint64_t counters[3] = {1, 2, 3};
    CHECK(link_encode_float(0x02, v, n, frame) == 0, "link_encode_float of %zu values is not refused", n);
    CHECK(link_encode(0x02, d, n, frame) == 0, "link_encode of %zu values is not refused", n);
    CHECK(link_transfer(0x02, d, n, frame, back, counters) == 0, "link_transfer of %zu values is not refused", n);
    CHECK(counters[0] == 1 && counters[1] == 2 && counters[2] == 3, "a refused transfer is counted");
    CHECK(frame[0] == 0, "a refused frame is written");
    CHECK(link_decode_float(frame, LINK_MAX_FRAME, 0x02, n, got) == LINK_TOO_MANY, "link_decode_float of %zu values", n);
    CHECK(link_decode(frame, LINK_MAX_FRAME, 0x02, n, back) == LINK_TOO_MANY, "link_decode of %zu values", n);

    /* A frame holding LINK_MAX_VALUES + 1 values: a receiver with room for LINK_MAX_VALUES refuses it. */
    uint8_t *payload = calloc(4 * n, 1), *big = malloc(2 * (3 + 4 * n) + 2);
    size_t len = frame_of_body(payload, 4 * n, 0x02, big);
    uint8_t type;
    size_t m;
    float *any = malloc(LINK_MAX_VALUES * sizeof *any);
    CHECK(link_decode_any(big, len, &type, &m, any) == LINK_BAD_LENGTH, "link_decode_any of %zu values", n);
    CHECK(link_decode_float(big, len, 0x02, LINK_MAX_VALUES, any) == LINK_BAD_LENGTH,
          "a frame one value longer than expected");
    free(v); free(got); free(d); free(back); free(frame); free(payload); free(big); free(any);
}

static int decode_status(const uint8_t *frame, size_t len, size_t n)
{
    float got[LINK_MAX_VALUES];
    return link_decode_float(frame, len, 0x01, n, got);
}

static int decode_any_status(const uint8_t *frame, size_t len)
{
    float got[LINK_MAX_VALUES];
    uint8_t type;
    size_t n;
    return link_decode_any(frame, len, &type, &n, got);
}

static void malformed(void)
{
    const uint8_t two_flags[] = {LINK_FLAG, LINK_FLAG}, one_flag[] = {LINK_FLAG};
    CHECK(decode_status(two_flags, 2, 0) == LINK_BAD_LENGTH, "an empty frame (two flags): %d", decode_status(two_flags, 2, 0));
    CHECK(decode_any_status(two_flags, 2) == LINK_BAD_LENGTH, "link_decode_any of two flags: %d",
          decode_any_status(two_flags, 2));
    CHECK(decode_status(one_flag, 1, 0) == LINK_MISSING_FLAG, "a lone flag");
    CHECK(decode_any_status(one_flag, 1) == LINK_MISSING_FLAG, "link_decode_any of a lone flag");
    CHECK(decode_status(one_flag, 0, 0) == LINK_MISSING_FLAG, "no bytes at all");

    uint8_t frame[LINK_MAX_FRAME];
    const uint8_t payload[6] = {1, 2, 3, 4, 5, 6};
    /* type and checksum only: a frame of no values, which link_decode_any reads as n = 0 */
    size_t len = frame_of_body(payload, 0, 0x01, frame);
    float got[LINK_MAX_VALUES];
    uint8_t type = 0;
    size_t n = 99;
    CHECK(link_decode_any(frame, len, &type, &n, got) == LINK_OK && type == 0x01 && n == 0,
          "a frame of no values: type %u, n %zu", type, n);
    CHECK(decode_status(frame, len, 0) == LINK_OK, "link_decode_float of a frame of no values");
    /* payloads that are not whole float32 values, checksums right */
    for (size_t bytes = 1; bytes <= 6; bytes++) {
        if (bytes == 4) continue;
        len = frame_of_body(payload, bytes, 0x01, frame);
        CHECK(decode_any_status(frame, len) == LINK_BAD_LENGTH, "link_decode_any of a %zu-byte payload: %d", bytes,
              decode_any_status(frame, len));
    }
    /* a flag byte sent unescaped inside a frame whose length and checksum are right */
    const uint8_t flagged[4] = {0x11, LINK_FLAG, 0x22, 0x33};
    len = frame_of_body(flagged, 4, 0x01, frame);          /* escapes the flag: 0x7D 0x5E */
    for (size_t i = 1; i + 1 < len; i++) {
        if (frame[i] == LINK_ESCAPE && frame[i + 1] == (LINK_FLAG ^ 0x20)) {
            frame[i] = LINK_FLAG;
            memmove(frame + i + 1, frame + i + 2, len - i - 2);
            len--;
            break;
        }
    }
    CHECK(decode_status(frame, len, 1) == LINK_FLAG_INSIDE, "an unescaped flag inside: %d", decode_status(frame, len, 1));
    CHECK(decode_any_status(frame, len) == LINK_FLAG_INSIDE, "link_decode_any: an unescaped flag inside");
    /* an escape as the last byte before the closing flag */
    len = frame_of_body(payload, 4, 0x01, frame);
    frame[len - 1] = LINK_ESCAPE;
    frame[len++] = LINK_FLAG;
    CHECK(decode_status(frame, len, 1) == LINK_BAD_ESCAPE, "an escape before the closing flag: %d",
          decode_status(frame, len, 1));
    CHECK(decode_any_status(frame, len) == LINK_BAD_ESCAPE, "link_decode_any: an escape before the closing flag");
    /* wrong type, wrong checksum: each with its own reason, both decoders */
    len = frame_of_body(payload, 4, 0x01, frame);
    float one;
    CHECK(link_decode_float(frame, len, 0x02, 1, &one) == LINK_BAD_TYPE, "a state frame read as a command");
    frame[2] ^= 0x01;
    CHECK(decode_status(frame, len, 1) == LINK_BAD_CHECKSUM, "a flipped payload bit");
    CHECK(decode_any_status(frame, len) == LINK_BAD_CHECKSUM, "link_decode_any: a flipped payload bit");
}

int main(void)
{
    const size_t sizes[] = {0, 1, 7, 18, LINK_MAX_VALUES - 1, LINK_MAX_VALUES};
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) round_trip(sizes[k]);
    too_many();
    malformed();
    printf("%d failed\n", failures);
    return failures ? 1 : 0;
}
