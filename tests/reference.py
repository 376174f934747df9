"""What a tree means, by plain recursion over the primitive table: the yardstick that
the fast evaluators (numeric.py, the engine's batches) are checked against."""

from __future__ import annotations

import numpy as np

from shapebreeder.expr.primitives import PRIMITIVES


def reference(tree, values, dtype):
    """The table's meaning of ``tree`` at ``values`` (a name -> array mapping)."""
    if isinstance(tree, str):
        return np.asarray(values[tree], dtype=dtype)
    if isinstance(tree, float):
        return np.asarray(tree, dtype=dtype)
    with np.errstate(all="ignore"):
        result = PRIMITIVES[tree[0]].numpy(*(reference(arg, values, dtype) for arg in tree[1:]))
    return np.asarray(result, dtype=dtype)
