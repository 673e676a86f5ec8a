"""The paper's Q-networks (Section IV, Fig. 7, 8 and 10).

All take the observation image ``[batch, 3, rows, cols]`` and return Q-values
``[batch, agents, 8]`` (the IDQL wrapper takes ``[batch, agents, 3, rows,
cols]``, one ego image per boat). Trunk: one 3x3 convolution with 16
filters (padding 1) and three dense layers of 512, ReLU between layers and
none on the output (the authors' ReLU on Q was a slip).
"""

from __future__ import annotations

import torch
from torch import nn

ACTIONS = 8


def _trunk(channels: int, rows: int, cols: int, filters: int, hidden: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(channels, filters, kernel_size=3, padding=1),
        nn.ReLU(),
        nn.Flatten(),
        nn.Linear(filters * rows * cols, hidden),
        nn.ReLU(),
        nn.Linear(hidden, hidden),
        nn.ReLU(),
        nn.Linear(hidden, hidden),
        nn.ReLU(),
    )


class CentralQNet(nn.Module):
    """DDQL: a shared trunk and one 8-output head per boat."""

    architecture = "ddql-central"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, filters: int = 16, hidden: int = 512):
        super().__init__()
        self.agents = agents
        self.trunk = _trunk(channels, rows, cols, filters, hidden)
        self.heads = nn.Linear(hidden, agents * ACTIONS)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.heads(self.trunk(state)).view(-1, self.agents, ACTIONS)


class DuelingQNet(nn.Module):
    """Dueling: V(s) from the shared trunk, one advantage head per boat,
    Q = V + (A - mean A) per boat (eq. 5)."""

    architecture = "dueling-central"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, filters: int = 16, hidden: int = 512):
        super().__init__()
        self.agents = agents
        self.trunk = _trunk(channels, rows, cols, filters, hidden)
        self.value = nn.Linear(hidden, 1)
        self.advantages = nn.Linear(hidden, agents * ACTIONS)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        h = self.trunk(state)
        a = self.advantages(h).view(-1, self.agents, ACTIONS)
        v = self.value(h).view(-1, 1, 1)
        return v + a - a.mean(dim=2, keepdim=True)


class SingleQNet(nn.Module):
    """One IDQL boat: the same trunk, 8 outputs, on its own ego image."""

    def __init__(self, channels: int, rows: int, cols: int, filters: int = 16, hidden: int = 512):
        super().__init__()
        self.trunk = _trunk(channels, rows, cols, filters, hidden)
        self.head = nn.Linear(hidden, ACTIONS)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(state))


class IndependentQNets(nn.Module):
    """IDQL: one independent network per boat; input ``[batch, agents, 3,
    rows, cols]`` (boat i's ego image at index i), output ``[batch, agents,
    8]``. Exported as one ONNX graph in this per-boat form."""

    architecture = "idql-independent"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, filters: int = 16, hidden: int = 512):
        super().__init__()
        self.agents = agents
        self.nets = nn.ModuleList(SingleQNet(channels, rows, cols, filters, hidden) for _ in range(agents))

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return torch.stack([net(state[:, i]) for i, net in enumerate(self.nets)], dim=1)


ARCHITECTURES = {
    "ddql": CentralQNet,
    "dueling": DuelingQNet,
    "idql": IndependentQNets,
}
