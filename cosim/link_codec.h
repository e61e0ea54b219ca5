/* The frame codec's interface (cosim/link_codec.c), for the master's library and the
 * firmware alike. A frame: 0x7E, escaped (type, float32 values little-endian, Fletcher-16),
 * 0x7E; at most LINK_MAX_VALUES values, so at most LINK_MAX_FRAME bytes. */
#ifndef LINK_CODEC_H
#define LINK_CODEC_H

#include <stddef.h>
#include <stdint.h>

/* The flag that opens and closes a frame, and the escape (the next byte XOR 0x20): the one
   place they are written (cosim/loop/link.py reads them from here). */
#define LINK_FLAG 0x7E
#define LINK_ESCAPE 0x7D
#define LINK_MAX_VALUES 64
#define LINK_MAX_FRAME (2 + 2 * (3 + 4 * LINK_MAX_VALUES))

/* Why a frame is rejected (cosim/link.py REASONS names them). */
enum {
    LINK_OK = 0, LINK_MISSING_FLAG, LINK_FLAG_INSIDE, LINK_BAD_ESCAPE, LINK_BAD_LENGTH, LINK_BAD_CHECKSUM,
    LINK_BAD_TYPE, LINK_TOO_MANY
};

unsigned link_fletcher16(const uint8_t *data, size_t n);
/* The frame of n values into out (room for LINK_MAX_FRAME bytes); its length, 0 if n is too large. */
size_t link_encode_float(uint8_t type, const float *values, size_t n, uint8_t *out);
/* The n values of a frame of the given type, or why it is rejected. */
int link_decode_float(const uint8_t *frame, size_t len, uint8_t type, size_t n, float *values);
/* Any well-formed frame: its type and values (room for LINK_MAX_VALUES), or why it is rejected. */
int link_decode_any(const uint8_t *frame, size_t len, uint8_t *type, size_t *n, float *values);

#endif
