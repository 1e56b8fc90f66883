"""Minimal references (``duration`` + ``sample(t)``) the controller tests drive with."""

from __future__ import annotations

from typing import Any

import numpy as np


class Hold:
    """A constant set-point ``q`` for ``duration`` seconds (zero q̇, q̈)."""

    def __init__(self, q: Any, duration: float) -> None:
        self.q = np.asarray(q, float)
        self.duration = float(duration)

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (q, q̇, q̈), each of shape ``np.shape(t) + (n,)``."""
        shape = np.shape(t) + self.q.shape
        return np.broadcast_to(self.q, shape).copy(), np.zeros(shape), np.zeros(shape)


class Sine:
    """q = q0 + a sin(w t) per joint (``a``, ``w`` scalars or (n,)), exact derivatives."""

    def __init__(self, q0: Any, a: Any, w: Any, duration: float) -> None:
        self.q0 = np.asarray(q0, float)
        self.a, self.w = (np.broadcast_to(x, self.q0.shape) for x in (a, w))
        self.duration = float(duration)

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (q, q̇, q̈), each of shape ``np.shape(t) + (n,)``."""
        t = np.asarray(t, float)[..., None]
        s, c = np.sin(self.w * t), np.cos(self.w * t)
        return self.q0 + self.a * s, self.a * self.w * c, -self.a * self.w**2 * s


class SmoothMove:
    """Rest-to-rest cubic motion between two configurations (duration, sample)."""

    def __init__(self, q0: Any, q1: Any, duration: float) -> None:
        self.q0 = np.asarray(q0, dtype=float)
        self.q1 = np.asarray(q1, dtype=float)
        self.duration = duration

    def sample(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (q, q̇, q̈), each of shape ``np.shape(t) + (n,)``."""
        T = self.duration
        u = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)[..., None]
        dq = self.q1 - self.q0
        return (
            self.q0 + (3 * u**2 - 2 * u**3) * dq,
            (6 * u - 6 * u**2) / T * dq,
            (6 - 12 * u) / T**2 * dq,
        )
