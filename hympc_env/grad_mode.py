"""The env's own torch grad mode, whatever its caller's.

The mlp gate predictor learns inside ``step`` (a gradient step per observed gate state), so
the env needs autograd on even when it is called from inside ``torch.no_grad()`` or
``torch.inference_mode()``, as skrl's trainers and torchrl's collectors call ``step``. Every
call of the env (:func:`hympc_env.threads.env_call`) and every torch method of the predictor
runs in :func:`own_grad_mode`: inference mode off, gradients on; on return the caller's
modes are as they were (torch's context managers restore them). Without torch imported it
does nothing.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])


@contextmanager
def own_grad_mode() -> Iterator[None]:
    """Run the block with torch's inference mode off and gradients on (a no-op without torch)."""
    torch = sys.modules.get("torch")
    if torch is None:
        yield
        return
    with torch.inference_mode(False), torch.enable_grad():
        yield


def in_own_grad_mode(function: F) -> F:
    """Decorate a function or method: it runs in :func:`own_grad_mode`."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with own_grad_mode():
            return function(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


__all__ = ["in_own_grad_mode", "own_grad_mode"]
