"""The Q-networks: the paper's (Section IV, Fig. 7, 8 and 10) and a fully
convolutional alternative.

All take the observation image ``[batch, 3, rows, cols]`` and return Q-values
``[batch, agents, 8]`` (the IDQL wrapper takes ``[batch, agents, 3, rows,
cols]``, one ego image per boat). The paper's trunk ("dense"): one 3x3
convolution with 16 filters (padding 1) and three dense layers of 512, ReLU
between layers and none on the output (the authors' ReLU on Q was a slip).
The "field" trunk (:class:`FieldQNet`) keeps the contract but not the dense
layers: see ``docs/RESULTS.md`` for why it exists.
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
    input_layout = "shared"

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
    input_layout = "shared"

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
    input_layout = "per_boat"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, filters: int = 16, hidden: int = 512):
        super().__init__()
        self.agents = agents
        self.nets = nn.ModuleList(SingleQNet(channels, rows, cols, filters, hidden) for _ in range(agents))

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return torch.stack([net(state[:, i]) for i, net in enumerate(self.nets)], dim=1)


class _ConvField(nn.Module):
    """A fully convolutional trunk: ``layers`` 3x3 convolutions (ReLU,
    padded to keep the grid), each after the first also fed the image-wide
    mean of its input (global context: where the rest of the lake still
    waits), then a 1x1 convolution to ``outputs`` maps. Translation
    equivariant: what it learns about one cell holds for every cell.
    ``dilations`` (one per layer, default all 1) widen what a cell sees:
    the receptive field's radius is their sum (1, 2, 4, 1: 8 cells, against
    4 undilated), so a boat's head can see water waiting across the lake."""

    def __init__(self, channels: int, filters: int, layers: int, outputs: int, dilations=None):
        super().__init__()
        if layers < 1:
            raise ValueError(f"conv layers {layers}: expected at least 1")
        dilations = list(dilations) if dilations else [1] * layers
        if len(dilations) != layers or any(d < 1 for d in dilations):
            raise ValueError(f"dilations {dilations}: expected {layers} (one per conv layer), each at least 1")
        self.dilations = dilations
        self.first = nn.Conv2d(channels, filters, kernel_size=3, padding=dilations[0], dilation=dilations[0])
        self.convs = nn.ModuleList(nn.Conv2d(filters, filters, kernel_size=3, padding=d, dilation=d)
                                   for d in dilations[1:])
        self.context = nn.ModuleList(nn.Linear(filters, filters) for _ in range(layers - 1))
        self.out = nn.Conv2d(filters, outputs, kernel_size=1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.relu(self.first(x))
        for conv, context in zip(self.convs, self.context):
            g = context(h.mean(dim=(2, 3)))
            h = torch.relu(conv(h) + g[:, :, None, None])
        return self.out(h), h.mean(dim=(2, 3))


class FieldQNet(nn.Module):
    """DDQL on a fully convolutional trunk (not the paper's dense trunk):
    the shared trunk maps the whole image to 8 Q-maps per boat, and boat
    i's head reads its maps at the cell painted in boat i's colour (a mask
    computed from the image itself, so the exported graph needs nothing
    but the image). Same contract: ``[batch, 3, H, W]`` in, ``[batch,
    agents, 8]`` out. With ``dueling``, Q = V + (A - mean A) with V from the
    trunk's pooled features."""

    input_layout = "shared"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, colours, filters: int = 32,
                 layers: int = 4, dueling: bool = False, dilations=None):
        super().__init__()
        if len(colours) < agents:
            raise ValueError(f"{agents} agents but only {len(colours)} boat colours")
        self.agents, self.rows, self.cols = agents, rows, cols
        self.dueling = dueling
        self.architecture = "dueling-field" if dueling else "ddql-field"
        self.field = _ConvField(channels, filters, layers, agents * ACTIONS, dilations)
        self.value = nn.Linear(filters, 1) if dueling else None
        self.register_buffer("colours", torch.tensor(colours[:agents], dtype=torch.float32).view(1, agents, 3, 1, 1))
        # The boat mask as two 1x1 convolutions (derived from ``colours``,
        # not saved): channel c minus boat i's colour, then -4 x the sum of
        # each boat's three absolute differences plus 1. The same function as
        # the broadcast form relu(1 - 4 sum_c |x_c - colour_ic|); as
        # convolutions and a matrix product, tract runs the mask and the
        # read-out in ~13 us instead of ~31 (docs/BENCHMARKS.md).
        select = torch.eye(3).repeat(agents, 1).view(3 * agents, 3, 1, 1)
        group = torch.zeros(agents, 3 * agents, 1, 1)
        for i in range(agents):
            group[i, 3 * i:3 * i + 3] = -4.0
        self.register_buffer("mask_select", select, persistent=False)
        self.register_buffer("mask_offset", -self.colours.reshape(3 * agents), persistent=False)
        self.register_buffer("mask_group", group, persistent=False)
        self.register_buffer("mask_one", torch.ones(agents), persistent=False)

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self._read(self.field(state), state)

    def _read(self, field: tuple[torch.Tensor, torch.Tensor], state: torch.Tensor) -> torch.Tensor:
        """Each boat's Q-values: the trunk's ``field`` (maps, pooled
        features) read at the cell painted in the boat's colour in the
        three-plane image ``state``."""
        maps, pooled = field
        cells = self.rows * self.cols
        maps = maps.view(-1, self.agents, ACTIONS, cells)
        # 1 exactly on boat i's cell, 0 elsewhere: the nearest other colour
        # (boat, land, dead boat, any water gray) is >= 0.5 away in L1.
        difference = nn.functional.conv2d(state, self.mask_select, self.mask_offset)  # [B, 3 agents, H, W]
        mask = torch.relu(nn.functional.conv2d(difference.abs(), self.mask_group, self.mask_one))  # [B, agents, H, W]
        q = torch.matmul(maps, mask.view(-1, self.agents, cells, 1)).view(-1, self.agents, ACTIONS)
        if self.dueling:
            q = self.value(pooled).view(-1, 1, 1) + q - q.mean(dim=2, keepdim=True)
        return q


class IndependentFieldQNets(nn.Module):
    """IDQL on the fully convolutional trunk: one independent network per
    boat, each a one-boat :class:`FieldQNet` whose boat colour is the
    viewer's (the ego view paints the viewer in the first boat colour,
    every other live boat in the third: ``docs/environment.md``), so its 8
    Q-maps are read at the viewer's cell of its own ego image. The same
    per-boat contract as :class:`IndependentQNets`: ``[batch, agents, 3, H,
    W]`` in, ``[batch, agents, 8]`` out. A viewer not on its image (dead)
    reads nothing: Q = 0."""

    architecture = "idql-field"
    input_layout = "per_boat"

    def __init__(self, channels: int, rows: int, cols: int, agents: int, viewer_colour, filters: int = 32,
                 layers: int = 4, dilations=None):
        super().__init__()
        self.agents = agents
        self.nets = nn.ModuleList(FieldQNet(channels, rows, cols, 1, [viewer_colour], filters=filters, layers=layers,
                                            dilations=dilations) for _ in range(agents))

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return torch.cat([net(state[:, i]) for i, net in enumerate(self.nets)], dim=1)


ARCHITECTURES = {
    "ddql": CentralQNet,
    "dueling": DuelingQNet,
    "idql": IndependentQNets,
}
