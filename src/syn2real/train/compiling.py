"""`torch.compile` for loss functions, with a fall-back to eager execution.

The photometric error (SSIM + L1) is ~30 elementwise passes over full-resolution images per call and the day
objective calls it 18 times a step; on a CPU those passes are memory bound, and inductor fuses them into a few
loops (measured on the project's 2-core CPU: 45 ms -> 9 ms forward+backward per call at 64x192, batch 8).
Compilation needs a C++ compiler; where it fails the function runs eagerly, with one warning.
"""

from __future__ import annotations

import functools
import warnings
from typing import Any, Callable, TypeVar

import torch

_F = TypeVar("_F", bound=Callable[..., Any])


def compiled_or_eager(fn: _F, enabled: bool) -> _F:
    """`fn` compiled with static shapes when `enabled`, else `fn` itself.

    The compiled function is tried on each call until it has succeeded once; if compiling raises (no C++
    compiler, an unsupported platform) the eager `fn` is used from then on and a warning names the cause.
    Numbers agree with eager execution to float32 rounding (~1e-5), not bit for bit.

    Args:
        fn: a pure tensor function.
        enabled: compile (True) or return `fn` unchanged (False).

    Returns:
        A function with `fn`'s signature.
    """
    if not enabled:
        return fn
    compiled = torch.compile(fn, dynamic=False)
    state = {"use": compiled, "proven": False}

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        if state["proven"]:
            return state["use"](*args, **kwargs)
        try:
            out = compiled(*args, **kwargs)
        except Exception as err:  # compiler missing or failing: keep training, eagerly
            warnings.warn(f"torch.compile of {fn.__qualname__} failed ({type(err).__name__}: "
                          f"{str(err).splitlines()[0] if str(err) else ''}); running it eagerly. Set "
                          f"'train.compile_losses: false' to skip the attempt.", RuntimeWarning, stacklevel=2)
            state["use"] = fn
            out = fn(*args, **kwargs)
        state["proven"] = True
        return out

    return call  # type: ignore[return-value]
