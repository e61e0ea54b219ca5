/* The serial link's frame codec (cosim/link.py has the format): HDLC-like flags and
 * escapes, a type byte, float32 little-endian payload, Fletcher-16 over type and payload.
 * In C because the master encodes and decodes two frames per controller sample: in Python
 * the codec cost more than the FMUs themselves. Loaded through ctypes by cosim/link.py.
 *
 * The same file is the firmware's codec (firmware/, docs/pil.md): its core works on float32
 * values only, and the host's double-valued API below is left out of the firmware's build
 * (LINK_CODEC_FLOAT_ONLY), which must hold no double arithmetic. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "link_codec.h"

#define FLAG LINK_FLAG
#define ESCAPE LINK_ESCAPE
#define XOR 0x20

#ifdef __GNUC__
#define EXPORT __attribute__((visibility("default")))
#else
#define EXPORT
#endif

EXPORT unsigned link_fletcher16(const uint8_t *data, size_t n)
{
    unsigned s1 = 0, s2 = 0;
    for (size_t i = 0; i < n; i++) {
        s1 = (s1 + data[i]) % 255;
        s2 = (s2 + s1) % 255;
    }
    return (s2 << 8) | s1;
}

static size_t put(uint8_t *out, size_t k, uint8_t byte)
{
    if (byte == FLAG || byte == ESCAPE) {
        out[k++] = ESCAPE;
        out[k++] = byte ^ XOR;
    } else {
        out[k++] = byte;
    }
    return k;
}

EXPORT size_t link_encode_float(uint8_t type, const float *values, size_t n, uint8_t *out)
{
    uint8_t body[3 + 4 * LINK_MAX_VALUES];
    if (n > LINK_MAX_VALUES) return 0;
    body[0] = type;
    for (size_t i = 0; i < n; i++) {
        uint32_t u;
        memcpy(&u, &values[i], sizeof u);
        for (int b = 0; b < 4; b++) body[1 + 4 * i + b] = (uint8_t)(u >> (8 * b));  /* little-endian */
    }
    size_t len = 1 + 4 * n;
    unsigned sum = link_fletcher16(body, len);
    body[len++] = (uint8_t)(sum >> 8);
    body[len++] = (uint8_t)(sum & 0xFF);
    size_t k = 0;
    out[k++] = FLAG;
    for (size_t i = 0; i < len; i++) k = put(out, k, body[i]);
    out[k++] = FLAG;
    return k;
}

/* The unescaped body (type, payload, checksum) of a frame into body, at most max bytes;
 * LINK_OK or why the frame is rejected. */
static int unframe(const uint8_t *frame, size_t len, uint8_t *body, size_t max, size_t *m)
{
    *m = 0;
    if (len < 2 || frame[0] != FLAG || frame[len - 1] != FLAG) return LINK_MISSING_FLAG;
    for (size_t i = 1; i + 1 < len; i++) {
        uint8_t b = frame[i];
        if (b == FLAG) return LINK_FLAG_INSIDE;
        if (b == ESCAPE) {
            if (i + 2 >= len) return LINK_BAD_ESCAPE;
            b = frame[++i] ^ XOR;
            if (b != FLAG && b != ESCAPE) return LINK_BAD_ESCAPE;
        }
        if (*m == max) return LINK_BAD_LENGTH;
        body[(*m)++] = b;
    }
    return LINK_OK;
}

static int checksum_ok(const uint8_t *body, size_t m)
{
    return link_fletcher16(body, m - 2) == ((unsigned)body[m - 2] << 8 | body[m - 1]);
}

static void payload(const uint8_t *body, size_t n, float *values)
{
    for (size_t i = 0; i < n; i++) {
        uint32_t u = 0;
        for (int b = 0; b < 4; b++) u |= (uint32_t)body[1 + 4 * i + b] << (8 * b);
        memcpy(&values[i], &u, sizeof u);
    }
}

EXPORT int link_decode_float(const uint8_t *frame, size_t len, uint8_t type, size_t n, float *values)
{
    uint8_t body[3 + 4 * LINK_MAX_VALUES];
    size_t m, expected = 3 + 4 * n;
    if (n > LINK_MAX_VALUES) return LINK_TOO_MANY;
    int status = unframe(frame, len, body, expected, &m);
    if (status != LINK_OK) return status;
    if (m != expected) return LINK_BAD_LENGTH;
    if (!checksum_ok(body, m)) return LINK_BAD_CHECKSUM;
    if (body[0] != type) return LINK_BAD_TYPE;
    payload(body, n, values);
    return LINK_OK;
}

EXPORT int link_decode_any(const uint8_t *frame, size_t len, uint8_t *type, size_t *n, float *values)
{
    uint8_t body[3 + 4 * LINK_MAX_VALUES];
    size_t m;
    int status = unframe(frame, len, body, sizeof body, &m);
    if (status != LINK_OK) return status;
    if (m < 3 || (m - 3) % 4 != 0) return LINK_BAD_LENGTH;
    if (!checksum_ok(body, m)) return LINK_BAD_CHECKSUM;
    *type = body[0];
    *n = (m - 3) / 4;
    payload(body, *n, values);
    return LINK_OK;
}

#ifndef LINK_CODEC_FLOAT_ONLY
/* The host's API: the master's values are doubles, sent as float32. */

/* Frame into out (room for 2 + 2 (3 + 4 n) bytes); returns its length, 0 if n is too large. */
EXPORT size_t link_encode(uint8_t type, const double *values, size_t n, uint8_t *out)
{
    float f[LINK_MAX_VALUES];
    if (n > LINK_MAX_VALUES) return 0;
    for (size_t i = 0; i < n; i++) f[i] = (float)values[i];
    return link_encode_float(type, f, n, out);
}

/* Values of a received frame; returns LINK_OK or why the frame is rejected. */
EXPORT int link_decode(const uint8_t *frame, size_t len, uint8_t type, size_t n, double *values)
{
    float f[LINK_MAX_VALUES];
    int status = link_decode_float(frame, len, type, n, f);
    if (status != LINK_OK) return status;
    for (size_t i = 0; i < n; i++) values[i] = f[i];
    return LINK_OK;
}

/* Encode values into frame, then decode that frame as the receiver does into received: one
 * call for a frame that arrives as sent. counters: frames, bytes, longest frame (bytes).
 * Returns the frame's length, 0 if it could not be made or read. */
EXPORT size_t link_transfer(uint8_t type, const double *values, size_t n, uint8_t *frame, double *received,
                            uint64_t counters[3])
{
    size_t len = link_encode(type, values, n, frame);
    if (len == 0 || link_decode(frame, len, type, n, received) != LINK_OK) return 0;
    counters[0] += 1;
    counters[1] += len;
    if (len > counters[2]) counters[2] = len;
    return len;
}
#endif
