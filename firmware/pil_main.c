/* The PIL firmware's main loop (docs/pil.md#the-protocol): frames in from USART1, one frame
 * back for each. The host first fills the setup vector (Ts, model parameters, the measurement
 * held before a first good one, the law's tuning) and starts a law; then, per sample, it may
 * send the reference's quintic for a new stretch and sends the measurement; the board answers
 * with the law's command, computed in float32 from the same CasADi-generated C as the FMUs.
 *
 * A frame the codec rejects (checksum, length, escape), or a state frame of the wrong length,
 * is counted, and the count goes back in every command frame; in flight the board still
 * runs that sample on the measurement it holds, at the next sample index, as the FMU
 * controller does with the link model's held values (cosim/link.py). */
#include <math.h>
#include <string.h>

#include "board.h"
#include "laws_generated.h"
#include "link_codec.h"
#include "pil_protocol.h"
#include "reference.h"

typedef int (*SampleFunction)(const float **arg, float **res, int *iw, float *w, int mem);

typedef struct {
    int id;
    SampleFunction sample;
    int n_tuning;
} Law;

/* The registry's laws (cosim/laws/registry.py), written into pil_protocol.h by the build. */
static const Law laws[] = {PIL_LAW_TABLE};

/* Everything the board keeps: one flight's worth, reset by START. */
static struct {
    float setup[PIL_SETUP_MAX];
    uint8_t set[PIL_SETUP_MAX];       /* 1: setup[i] was sent */
    const Law *law;                   /* NULL until START */
    float held[2 * PIL_N_Q];          /* q, qd of the last good state frame */
    float integral[PIL_N_E], e_prev[PIL_N_E];
    float first;                      /* 1 until the first sample is computed */
    float next_k;                     /* the sample a rejected frame stands for */
    Reference reference;
    float good, rejected;             /* frames, since reset */
    uint32_t most_ticks;
} board;

static float w[LAWS_W];
static int iw[LAWS_IW];
static uint8_t out_frame[LINK_MAX_FRAME];

static void send(uint8_t type, const float *values, size_t n)
{
    usart_write(out_frame, link_encode_float(type, values, n, out_frame));
}

static void acknowledge(uint8_t type, float value, int error)
{
    const float v[PIL_ACK_VALUES] = {(float)type, value, (float)error};
    send(PIL_ACK, v, PIL_ACK_VALUES);
}

/* A whole number in [0, 2^24): the integers the protocol sends as float32 */
static int whole(float v)
{
    return v >= 0.0f && v < 16777216.0f && v == floorf(v);
}

static void setup(const float *v, size_t n)
{
    if (n < 1 || !whole(v[0]) || v[0] + (float)(n - 1) > (float)PIL_SETUP_MAX) {
        acknowledge(PIL_SETUP, n ? v[0] : 0.0f, PIL_ERROR_OFFSET);
        return;
    }
    size_t offset = (size_t)v[0];
    for (size_t i = 1; i < n; i++) {
        board.setup[offset + i - 1] = v[i];
        board.set[offset + i - 1] = 1;
    }
    board.law = NULL;          /* a changed setup needs a new START */
    acknowledge(PIL_SETUP, v[0], 0);
}

static void start(const float *v, size_t n)
{
    const Law *law = NULL;
    for (size_t i = 0; n == 2 && i < sizeof laws / sizeof laws[0]; i++)
        if ((float)laws[i].id == v[0]) law = &laws[i];
    if (!law) {
        acknowledge(PIL_START, n ? v[0] : 0.0f, PIL_ERROR_LAW);
        return;
    }
    int size = PIL_SETUP_TUNING + law->n_tuning;
    if (v[1] != (float)size) {   /* the host's setup vector is not this firmware's layout */
        acknowledge(PIL_START, v[1], PIL_ERROR_SIZE);
        return;
    }
    for (int i = 0; i < size; i++) {
        if (!board.set[i]) {
            acknowledge(PIL_START, (float)i, PIL_ERROR_INCOMPLETE);
            return;
        }
        if (!isfinite(board.setup[i])) {
            acknowledge(PIL_START, (float)i, PIL_ERROR_NOT_FINITE);
            return;
        }
    }
    board.law = law;
    memcpy(board.held, &board.setup[PIL_SETUP_Q_HOLD], sizeof board.held);
    memset(board.integral, 0, sizeof board.integral);
    memset(board.e_prev, 0, sizeof board.e_prev);
    memset(&board.reference, 0, sizeof board.reference);
    board.first = 1.0f;
    board.next_k = 0.0f;
    board.good = board.rejected = 0.0f;
    board.most_ticks = 0;
    acknowledge(PIL_START, v[0], 0);
}

/* The command of sample k from the held measurement; ticks counted from `began`. */
static void command(float k, uint32_t began)
{
    const float Ts = board.setup[PIL_SETUP_TS];
    float q_r[PIL_CHANNELS], qd_r[PIL_CHANNELS], qdd_r[PIL_CHANNELS];
    float reply[PIL_COMMAND_VALUES];
    float *gamma = &reply[1], e[PIL_N_E], integral[PIL_N_E];
    const float *arg[LAWS_ARG];
    float *res[LAWS_RES];
    reference_at(&board.reference, k, Ts, q_r, qd_r, qdd_r);
    arg[SAMPLE_IN_q] = &board.held[0];
    arg[SAMPLE_IN_qd] = &board.held[PIL_N_Q];
    arg[SAMPLE_IN_q_r] = q_r;
    arg[SAMPLE_IN_qd_r] = qd_r;
    arg[SAMPLE_IN_qdd_r] = qdd_r;
    arg[SAMPLE_IN_int_prev] = board.integral;
    arg[SAMPLE_IN_e_prev] = board.e_prev;
    arg[SAMPLE_IN_first] = &board.first;
    arg[SAMPLE_IN_Ts] = &board.setup[PIL_SETUP_TS];
    arg[SAMPLE_IN_p] = &board.setup[PIL_SETUP_P];
    arg[SAMPLE_IN_tuning] = &board.setup[PIL_SETUP_TUNING];
    res[SAMPLE_OUT_Gamma] = gamma;
    res[SAMPLE_OUT_e] = e;
    res[SAMPLE_OUT_int] = integral;
    board.law->sample(arg, res, iw, w, 0);
    memcpy(board.integral, integral, sizeof integral);
    memcpy(board.e_prev, e, sizeof e);
    board.first = 0.0f;
    board.next_k = k + 1.0f;
    reply[0] = k;
    reply[1 + PIL_N_GAMMA] = board.rejected;
    uint32_t ticks = ticks_since(began);
    if (ticks > board.most_ticks) board.most_ticks = ticks;
    reply[2 + PIL_N_GAMMA] = (float)ticks;
    send(PIL_COMMAND, reply, PIL_COMMAND_VALUES);
}

static void report(void)
{
    const float v[PIL_REPORT_VALUES] = {board.good, board.rejected, (float)stack_used_bytes(),
                                        (float)stack_size_bytes(), (float)board.most_ticks,
                                        board.law ? (float)board.law->id : 0.0f};
    send(PIL_REPORT, v, PIL_REPORT_VALUES);
}

static void handle(const uint8_t *frame, size_t len, uint32_t began)
{
    uint8_t type = 0;
    size_t n = 0;
    float v[LINK_MAX_VALUES];
    int status = link_decode_any(frame, len, &type, &n, v);
    /* A state frame of the wrong length is rejected as the host's link rejects it. */
    if (status == LINK_OK && type == PIL_STATE && n != PIL_STATE_VALUES) status = LINK_BAD_LENGTH;
    if (status != LINK_OK) {
        board.rejected += 1.0f;
        if (board.law) command(board.next_k, began);
        else acknowledge(0, 0.0f, PIL_ERROR_REJECTED);
        return;
    }
    board.good += 1.0f;
    if (type == PIL_SETUP) {
        setup(v, n);
    } else if (type == PIL_START) {
        start(v, n);
    } else if (type == PIL_STATUS && n == 0) {
        report();
    } else if ((type == PIL_REFERENCE || type == PIL_STATE) && !board.law) {
        acknowledge(type, 0.0f, PIL_ERROR_NOT_STARTED);
    } else if (type == PIL_REFERENCE && n == PIL_REFERENCE_VALUES && whole(v[0])) {
        board.reference.k0 = v[0];
        board.reference.dt0 = v[1];
        memcpy(board.reference.coef, &v[2], sizeof board.reference.coef);
        acknowledge(PIL_REFERENCE, v[0], 0);
    } else if (type == PIL_STATE && n == PIL_STATE_VALUES && whole(v[0])) {
        memcpy(board.held, &v[1], sizeof board.held);
        command(v[0], began);
    } else {
        acknowledge(type, (float)n, PIL_ERROR_TYPE);
    }
}

int main(void)
{
    static uint8_t frame[LINK_MAX_FRAME];
    size_t len = 1;
    int too_long = 0;
    clock_init();
    usart_init();
    ticks_init();
    frame[0] = LINK_FLAG;
    for (;;) {
        /* A flag both ends a frame and opens the next, so a lost flag costs one frame, not sync. */
        uint8_t byte = usart_read();
        if (byte != LINK_FLAG) {
            if (len < sizeof frame - 1) frame[len++] = byte;
            else too_long = 1;
            continue;
        }
        if (len > 1 || too_long) {
            uint32_t began = ticks_now();
            frame[len++] = byte;
            handle(frame, too_long ? 0 : len, began);   /* length 0: rejected as no frame */
        }
        len = 1;
        too_long = 0;
    }
}
