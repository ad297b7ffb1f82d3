"""The loop's scalar inputs as the first kernel stored them (``data/kernel_reference.npz``):
one float array with the slots in this order, flags as 0/1.  The loop now takes named
inputs (``kernel.layout.LoopInputs``); these helpers translate, for the tests that feed the
stored inputs to today's loop or compare today's scenes with them."""
from __future__ import annotations

import numpy as np

from kernel import layout as Y

#: slot -> (LoopInputs field, index inside a tuple field or None), as stored then
SLOTS = (("dt", None), ("n_steps", None), ("m_b", None), ("k_c", None), ("v_in", None),
         ("crook", None), ("keep_memory", None), ("elastic", None),
         ("centred_damping", None), ("half", None), ("early_stop", None),
         ("settle_time", None), ("flex_soft", None), ("residual_limit", None),
         ("scale", None), ("rec_every", None), ("ic", None), ("mid_estimate", None),
         ("mid_weights", 0), ("mid_weights", 1), ("mid_weights", 2))
_INT = {"n_steps", "rec_every", "ic"}
_BOOL = {"crook", "keep_memory", "elastic", "centred_damping", "half", "early_stop",
         "mid_estimate"}


def from_legacy(sc: np.ndarray) -> Y.LoopInputs:
    """LoopInputs from a stored slot array; the inputs added since get the values that
    leave the old behaviour: pinned supports, a hit on the contact node (xi = 0) whose
    right-hand moment weights are the left-hand ones from connection ic on, no cut, the
    explicit step."""
    assert len(sc) == len(SLOTS), len(sc)
    f = {}
    for (name, k), v in zip(SLOTS, sc):
        v = float(v)
        if k is not None:
            f.setdefault(name, [0.0, 0.0, 0.0])[k] = v
        else:
            f[name] = int(v) if name in _INT else (v > 0.5 if name in _BOOL else v)
    f["mid_weights"] = tuple(f["mid_weights"])
    return Y.LoopInputs(**f, xi=0.0, right_offset=0, right_weights=f["mid_weights"],
                        support_kind=0, k_support=0.0, c_support=0.0, s_support=0.0,
                        cut_at=0, implicit_bending=False, implicit_stem=False)


def to_legacy(inp: Y.LoopInputs) -> np.ndarray:
    """The stored slot array of ``inp`` (what the first kernel would have been given)."""
    vals = []
    for name, k in SLOTS:
        v = getattr(inp, name)
        vals.append(float(v[k] if k is not None else v))
    return np.array(vals)
