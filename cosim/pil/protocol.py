"""The PIL protocol's frames (docs/pil.md#the-protocol): the one description of them, read by
the host (cosim/pil/board.py) and written into the firmware's pil_protocol.h by the build.

Every frame is a link frame (cosim/loop/link.py: flags, escapes, type byte, float32 values,
Fletcher-16). The host speaks first and the board answers every frame it receives with
exactly one frame, so the two stay in lock-step. Integers (indexes, counts) travel as
float32, exact below 2**24."""
from ..columns import N_GAMMA as _N_GAMMA, Q_NAMES, QC_NAMES
from ..laws.registry import LAWS as REGISTERED
from ..laws.signature import SAMPLE_INPUTS
from ..loop.link import PAPER_BAUD
from ..parameters import N_MODEL_PARAMETERS

# host -> board
SETUP = 0x21        # [offset, values...]: part of the setup vector
START = 0x22        # [law, values set]: the setup is complete; reset the law's state
REFERENCE = 0x23    # [k0, dt0, coefficients...]: the reference's quintic from sample k0 on
STATE = 0x24        # [k, q, qd]: the measurement of sample k
STATUS = 0x25       # []: the board's counters
# board -> host
ACK = 0x31          # [type acknowledged, value, error]
COMMAND = 0x32      # [k, Gamma, frames rejected, ticks]
REPORT = 0x33       # [frames good, frames rejected, stack used, stack size, most ticks, law]

LAWS = {law.name: law.pil_id for law in REGISTERED}
N_Q, N_GAMMA, N_E = len(Q_NAMES), _N_GAMMA, len(QC_NAMES)
CHANNELS, ORDER = len(QC_NAMES), 6       # the reference: psi, x, y, z, b1, b2, b3; quintics
SETUP_CHUNK = 60                         # values per SETUP frame (a link frame holds 64)
STATE_VALUES = 1 + 2 * N_Q
COMMAND_VALUES = 1 + N_GAMMA + 2
REFERENCE_VALUES = 2 + CHANNELS * ORDER
REPORT_VALUES = 6
ACK_VALUES = 3
# ACK errors
ACK_ERRORS = {1: ("REJECTED", "the frame was rejected (checksum, length or escape)"),
              2: ("OFFSET", "setup values beyond the setup vector"),
              3: ("LAW", "unknown law"),
              4: ("INCOMPLETE", "not every setup value was set"),
              5: ("NOT_FINITE", "a setup value is not finite"),
              6: ("NOT_STARTED", "a reference or state before START"),
              7: ("TYPE", "unknown frame type or length"),
              8: ("SIZE", "the setup vector's size is not the firmware's (a firmware from another "
                          "version of cosim/pil/protocol.py?)")}

# The tuning vector per law: the FMU's variables it is read from, in the order the law takes
# them (the registry's `reads`), and its size (the build checks it against the laws' functions).
TUNING_VARIABLES = {law.name: law.reads for law in REGISTERED}
TUNING_SIZES = {law.name: law.tuning_size() for law in REGISTERED}
# The setup vector: Ts, the model parameters, the measurement held before a first good state
# frame, then the law's tuning (its calculated parameters included, as the FMU computed them).
SETUP_LAYOUT = (("Ts", 1), ("p", N_MODEL_PARAMETERS), ("q_hold", N_Q), ("qd_hold", N_Q))


def setup_offsets():
    offsets, start = {}, 0
    for name, size in SETUP_LAYOUT:
        offsets[name] = start
        start += size
    offsets["tuning"] = start
    return offsets


def setup_size(law):
    return setup_offsets()["tuning"] + TUNING_SIZES[law]


def c_header():
    """pil_protocol.h for the firmware."""
    offsets = setup_offsets()
    lines = ["/* Written by the build from cosim/pil/protocol.py: the PIL frames (docs/pil.md#the-protocol). */",
             "#ifndef PIL_PROTOCOL_H", "#define PIL_PROTOCOL_H"]
    for name in ("SETUP", "START", "REFERENCE", "STATE", "STATUS", "ACK", "COMMAND", "REPORT"):
        lines.append(f"#define PIL_{name} 0x{globals()[name]:02X}")
    # The firmware's table of laws: {PIL id, generated sample function, tuning size} each.
    lines.append("#define PIL_LAW_TABLE " + ", ".join(
        f"{{.id = {law.pil_id}, .sample = {law.sample_name}, .n_tuning = {TUNING_SIZES[law.name]}}}"
        for law in REGISTERED))
    for name in ("N_Q", "N_GAMMA", "N_E", "CHANNELS", "ORDER", "STATE_VALUES", "COMMAND_VALUES", "REFERENCE_VALUES",
                 "REPORT_VALUES", "ACK_VALUES"):
        lines.append(f"#define PIL_{name} {globals()[name]}")
    lines.append(f"#define PIL_N_P {N_MODEL_PARAMETERS}")
    for name, offset in offsets.items():
        lines.append(f"#define PIL_SETUP_{name.upper()} {offset}")
    lines.append(f"#define PIL_SETUP_MAX {setup_offsets()['tuning'] + max(TUNING_SIZES.values())}")
    for code, (name, _) in ACK_ERRORS.items():
        lines.append(f"#define PIL_ERROR_{name} {code}")
    lines.append(f"#define PIL_SAMPLE_N_IN {len(SAMPLE_INPUTS)}")
    lines.append(f"#define PIL_BAUD {PAPER_BAUD}u")
    lines += ["#endif", ""]
    return "\n".join(lines)
