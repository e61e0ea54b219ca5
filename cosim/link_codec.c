/* The serial link's frame codec (cosim/link.py has the format): HDLC-like flags and
 * escapes, a type byte, float32 little-endian payload, Fletcher-16 over type and payload.
 * In C because the master encodes and decodes two frames per controller sample: in Python
 * the codec cost more than the FMUs themselves. Loaded through ctypes by cosim/link.py. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define FLAG 0x7E
#define ESCAPE 0x7D
#define XOR 0x20
#define MAX_VALUES 64

enum { OK = 0, MISSING_FLAG, FLAG_INSIDE, BAD_ESCAPE, BAD_LENGTH, BAD_CHECKSUM, BAD_TYPE, TOO_MANY };

__attribute__((visibility("default"))) unsigned link_fletcher16(const uint8_t *data, size_t n)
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

/* Frame into out (room for 2 + 2 (3 + 4 n) bytes); returns its length, 0 if n is too large. */
__attribute__((visibility("default"))) size_t link_encode(uint8_t type, const double *values, size_t n,
                                                          uint8_t *out)
{
    uint8_t body[3 + 4 * MAX_VALUES];
    if (n > MAX_VALUES) return 0;
    body[0] = type;
    for (size_t i = 0; i < n; i++) {
        float f = (float)values[i];
        uint32_t u;
        memcpy(&u, &f, sizeof u);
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

/* Values of a received frame; returns OK or why the frame is rejected. */
__attribute__((visibility("default"))) int link_decode(const uint8_t *frame, size_t len, uint8_t type,
                                                       size_t n, double *values)
{
    uint8_t body[3 + 4 * MAX_VALUES];
    size_t m = 0, expected = 3 + 4 * n;
    if (n > MAX_VALUES) return TOO_MANY;
    if (len < 2 || frame[0] != FLAG || frame[len - 1] != FLAG) return MISSING_FLAG;
    for (size_t i = 1; i + 1 < len; i++) {
        uint8_t b = frame[i];
        if (b == FLAG) return FLAG_INSIDE;
        if (b == ESCAPE) {
            if (i + 2 >= len) return BAD_ESCAPE;
            b = frame[++i] ^ XOR;
            if (b != FLAG && b != ESCAPE) return BAD_ESCAPE;
        }
        if (m == expected) return BAD_LENGTH;
        body[m++] = b;
    }
    if (m != expected) return BAD_LENGTH;
    if (link_fletcher16(body, m - 2) != ((unsigned)body[m - 2] << 8 | body[m - 1])) return BAD_CHECKSUM;
    if (body[0] != type) return BAD_TYPE;
    for (size_t i = 0; i < n; i++) {
        uint32_t u = 0;
        for (int b = 0; b < 4; b++) u |= (uint32_t)body[1 + 4 * i + b] << (8 * b);
        float f;
        memcpy(&f, &u, sizeof f);
        values[i] = f;
    }
    return OK;
}

/* Encode values into frame, then decode that frame as the receiver does into received: one
 * call for a frame that arrives as sent. counters: frames, bytes, longest frame (bytes).
 * Returns the frame's length, 0 if it could not be made or read. */
__attribute__((visibility("default"))) size_t link_transfer(uint8_t type, const double *values, size_t n,
                                                            uint8_t *frame, double *received,
                                                            uint64_t counters[3])
{
    size_t len = link_encode(type, values, n, frame);
    if (len == 0 || link_decode(frame, len, type, n, received) != OK) return 0;
    counters[0] += 1;
    counters[1] += len;
    if (len > counters[2]) counters[2] = len;
    return len;
}
