"""Shared timing helper for the benchmark scripts (median of repeated batches)."""

from __future__ import annotations

import time
from collections.abc import Callable


def per_call_us(
    fn: Callable[[], object], *, number: int = 2000, repeat: int = 15
) -> float:
    """Return the median over ``repeat`` batches of the per-call time in µs."""
    fn()  # warm up
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number * 1e6)
    samples.sort()
    return samples[len(samples) // 2]


def interleaved_us(
    fns: dict[str, Callable[[], object]], *, number: int = 2000, repeat: int = 15
) -> dict[str, float]:
    """Time several callables in interleaved batches (fair under a noisy CPU)."""
    for fn in fns.values():
        fn()
    samples: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for key, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            samples[key].append((time.perf_counter() - t0) / number * 1e6)
    return {k: sorted(v)[len(v) // 2] for k, v in samples.items()}
