"""Strict JSON, as every file the project writes is: a value that is not finite (an index of a
run that overflowed, a ratio against a zero or NaN baseline) is written as null, never as the
bare NaN or Infinity that Python's json module writes and strict parsers refuse."""
import json
import math

import numpy as np


def strict(x):
    """x with every non-finite float replaced by None, numpy values as Python's."""
    if isinstance(x, dict):
        return {k: strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [strict(v) for v in x]
    if isinstance(x, np.ndarray):
        return strict(x.tolist())
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def dumps(obj, **kwargs):
    """json.dumps of strict(obj); allow_nan=False makes a value missed here an error, not NaN."""
    return json.dumps(strict(obj), allow_nan=False, **kwargs)
