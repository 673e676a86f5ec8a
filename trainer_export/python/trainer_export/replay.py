"""A fixed-size replay memory shared by all boats (the paper's Algorithm 1)."""

from __future__ import annotations

import numpy as np
import torch


class Replay:
    """Ring buffer of transitions ``(s, a[agents], r[agents], s', done)``."""

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], agents: int, rng: np.random.Generator):
        self.capacity = capacity
        self.rng = rng
        self.s = np.zeros((capacity, *obs_shape), np.float32)
        self.s2 = np.zeros((capacity, *obs_shape), np.float32)
        self.a = np.zeros((capacity, agents), np.int64)
        self.r = np.zeros((capacity, agents), np.float32)
        self.done = np.zeros((capacity,), np.float32)
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, s, a, r, s2, done) -> None:
        """Adds a batch of transitions (first axis: environments)."""
        for k in range(len(s)):
            i = self.cursor
            self.s[i], self.a[i], self.r[i], self.s2[i], self.done[i] = s[k], a[k], r[k], s2[k], float(done[k])
            self.cursor = (i + 1) % self.capacity
            self.size = min(self.size + 1, self.capacity)

    def sample(self, batch: int):
        idx = self.rng.integers(0, self.size, size=batch)
        return (
            torch.from_numpy(self.s[idx]),
            torch.from_numpy(self.a[idx]),
            torch.from_numpy(self.r[idx]),
            torch.from_numpy(self.s2[idx]),
            torch.from_numpy(self.done[idx]),
        )
