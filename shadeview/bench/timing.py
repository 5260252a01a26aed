"""Frame timing shared by the benchmark sections: warm-up, then interleaved medians."""

from __future__ import annotations

import time

import numpy as np


def interleaved(variants: dict, frames: int, warmup: int = 3) -> dict[str, dict]:
    """Time every callable of ``variants`` round-robin, so machine noise hits all alike.

    Each call must finish its GPU work (a readback does). Returns per variant
    the median, p25 and p75 in milliseconds and the frame count.
    """
    return {name: summary(s) for name, s in interleaved_samples(variants, frames, warmup).items()}


def interleaved_samples(variants: dict, frames: int, warmup: int = 3) -> dict[str, list[float]]:
    """Every sample in ms of ``interleaved``'s run, kept in order, so that a round's ratios pair frames drawn
    within a second of each other."""
    names = list(variants)
    for _ in range(warmup):
        for name in names:
            variants[name]()
    samples = {name: [] for name in names}
    for i in range(frames):
        order = names[i % len(names):] + names[: i % len(names)]  # rotate who goes first
        for name in order:
            t0 = time.perf_counter()
            variants[name]()
            samples[name].append((time.perf_counter() - t0) * 1e3)
    return samples


def summary(samples_ms) -> dict:
    s = np.asarray(samples_ms, dtype=np.float64)
    return {"median_ms": float(np.median(s)), "p25_ms": float(np.percentile(s, 25)),
            "p75_ms": float(np.percentile(s, 75)), "frames": int(s.size)}


def once_ms(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) * 1e3
