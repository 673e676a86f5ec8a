"""A fixed-size replay memory shared by all boats (the paper's Algorithm 1),
and the n-step accumulator that feeds it."""

from __future__ import annotations

from collections import deque

import numpy as np
import torch


class Replay:
    """Ring buffer of transitions ``(s, a[agents], r[agents], s', done,
    discount)``: ``discount`` is what the bootstrapped value of ``s'`` is
    multiplied by (gamma for a one-step transition, gamma^n for n steps)."""

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], agents: int, rng: np.random.Generator):
        self.capacity = capacity
        self.rng = rng
        self.s = np.zeros((capacity, *obs_shape), np.float32)
        self.s2 = np.zeros((capacity, *obs_shape), np.float32)
        self.a = np.zeros((capacity, agents), np.int64)
        self.r = np.zeros((capacity, agents), np.float32)
        self.done = np.zeros((capacity,), np.float32)
        self.discount = np.zeros((capacity,), np.float32)
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, s, a, r, s2, done, discount: float) -> None:
        """Adds one transition."""
        i = self.cursor
        self.s[i], self.a[i], self.r[i], self.s2[i] = s, a, r, s2
        self.done[i], self.discount[i] = float(done), discount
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
            torch.from_numpy(self.discount[idx]),
        )


class NStep:
    """Turns each environment's one-step transitions into n-step ones:
    ``(s_t, a_t, r_t + g r_{t+1} + ... + g^{m-1} r_{t+m-1}, s_{t+m}, done,
    g^m)`` with m = n, or fewer steps where the episode ends first (then
    ``done`` and nothing is bootstrapped). n = 1 is the plain transition."""

    def __init__(self, n: int, gamma: float, envs: int, replay: Replay):
        if n < 1:
            raise ValueError(f"n-step {n}: expected at least 1")
        self.n, self.gamma, self.replay = n, gamma, replay
        self.pending = [deque() for _ in range(envs)]

    def add(self, s, a, r, s2, done) -> None:
        """One environment step of every environment (first axis)."""
        for k in range(len(s)):
            q = self.pending[k]
            q.append((s[k].copy(), a[k].copy(), r[k].astype(np.float32)))
            if done[k]:
                while q:
                    self._emit(q, s2[k], True)
            elif len(q) == self.n:
                self._emit(q, s2[k], False)

    def _emit(self, q: deque, s2, done: bool) -> None:
        s, a, _ = q[0]
        ret = np.zeros_like(q[0][2])
        for j, (_, _, r) in enumerate(q):
            ret += np.float32(self.gamma ** j) * r
        self.replay.add(s, a, ret, s2, done, np.float32(self.gamma ** len(q)))
        q.popleft()
