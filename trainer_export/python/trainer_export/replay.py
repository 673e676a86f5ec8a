"""A fixed-size replay memory shared by all boats (the paper's Algorithm 1),
and the n-step accumulator that feeds it."""

from __future__ import annotations

from collections import deque

import numpy as np
import torch


class Replay:
    """Ring buffer of transitions ``(s, a[agents], r[agents], s', done,
    discount, label[agents], legal'[agents, 8], margins[agents, 8])``:
    ``discount`` is what the
    bootstrapped value of ``s'`` is multiplied by (gamma for a one-step
    transition, gamma^n for n steps); ``label`` is the planner's move for
    each boat in ``s`` (-1: none, e.g. it would stay, which the network
    cannot say); ``legal'`` the moves each boat may take in ``s'`` (all
    when not given); ``margins`` what each move must stay below the
    label's Q-value by in the large-margin loss (0 when not given)."""

    def __init__(self, capacity: int, obs_shape: tuple[int, ...], agents: int, rng: np.random.Generator):
        self.capacity = capacity
        self.rng = rng
        self.s = np.zeros((capacity, *obs_shape), np.float32)
        self.s2 = np.zeros((capacity, *obs_shape), np.float32)
        self.a = np.zeros((capacity, agents), np.int64)
        self.r = np.zeros((capacity, agents), np.float32)
        self.done = np.zeros((capacity,), np.float32)
        self.discount = np.zeros((capacity,), np.float32)
        self.label = np.full((capacity, agents), -1, np.int64)
        self.legal2 = np.ones((capacity, agents, 8), bool)
        self.margins = np.zeros((capacity, agents, 8), np.float32)
        self.size = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.size

    def add(self, s, a, r, s2, done, discount: float, label=None, legal2=None, margins=None) -> None:
        """Adds one transition (``label``: the planner's moves in ``s``;
        ``legal2``: the legal moves in ``s'``; ``margins``: per boat and
        move, for the labels)."""
        i = self.cursor
        self.s[i], self.a[i], self.r[i], self.s2[i] = s, a, r, s2
        self.done[i], self.discount[i] = float(done), discount
        self.label[i] = -1 if label is None else label
        self.legal2[i] = True if legal2 is None else legal2
        self.margins[i] = 0.0 if margins is None else margins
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
            torch.from_numpy(self.label[idx]),
            torch.from_numpy(self.legal2[idx]),
            torch.from_numpy(self.margins[idx]),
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

    def add(self, s, a, r, s2, done, label=None, legal2=None, margins=None) -> None:
        """One environment step of every environment (first axis);
        ``label``: the planner's moves in ``s`` (or None); ``legal2``: the
        legal moves in ``s2`` (or None: all); ``margins``: the labels'
        margins per boat and move (or None)."""
        for k in range(len(s)):
            q = self.pending[k]
            q.append((s[k].copy(), a[k].copy(), r[k].astype(np.float32),
                      None if label is None else label[k].copy(),
                      None if margins is None else margins[k].copy()))
            after = None if legal2 is None else legal2[k]
            if done[k]:
                while q:
                    self._emit(q, s2[k], True, after)
            elif len(q) == self.n:
                self._emit(q, s2[k], False, after)

    def _emit(self, q: deque, s2, done: bool, legal2) -> None:
        s, a, _, label, margins = q[0]
        ret = np.zeros_like(q[0][2])
        for j, (_, _, r, _, _) in enumerate(q):
            ret += np.float32(self.gamma ** j) * r
        self.replay.add(s, a, ret, s2, done, np.float32(self.gamma ** len(q)), label, legal2, margins)
        q.popleft()
