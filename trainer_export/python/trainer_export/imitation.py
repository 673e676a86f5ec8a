"""How closely a network follows the fleet planner that teaches it: the
states the network visits, labelled by the planner offered the network's
own joint move (the boat's decision, ``firmware_sim evaluate --policy NET
--planner I``), the share of moves the two agree on, and a fresh network
fitted to those labels by cross-entropy (behaviour cloning), to see what a
trunk of a given size can learn from them, with the image alone or with
more planes: the mission step, or the idleness and the importance that the
image's gray holds as one product."""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from . import _env
from .nets import FieldQNet
from .train import ACTIONS, TrainConfig, _dilations, make_net, random_legal, run_identity


@dataclass
class Labelled:
    """States and what was done in them: ``obs`` [S, 3, H, W]; ``moves``
    [S, N] the network's moves through the conflict rule (``ACTIONS``:
    stay); ``labels`` [S, N] the teacher's (-1: stay, which the network
    cannot say); ``values`` [S, N, 8] what each move is worth to the
    teacher's plan as the boat's first move (NaN: unknown); ``steps`` [S]
    the mission step of each state; ``fields`` [S, 2, H, W] its idleness and
    importance planes (``BatchEnv.fields``)."""

    obs: np.ndarray
    moves: np.ndarray
    labels: np.ndarray
    values: np.ndarray
    steps: np.ndarray
    fields: np.ndarray


class PlanesFieldQNet(FieldQNet):
    """A diagnostic, never exported: :class:`FieldQNet` whose trunk is also
    fed more planes after the image's three (:func:`with_planes`); each
    boat's head is read from the image's three planes as before. It asks
    whether what the image does not show (the step), or shows only as a
    product (idleness and importance), is what a network needs to follow
    its teacher."""

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self._read(self.field(state), state[:, :3])


def with_planes(obs: np.ndarray, steps: np.ndarray | None = None, mission_steps: int = 30,
                fields: np.ndarray | None = None) -> np.ndarray:
    """``obs`` [S, 3, H, W] with more planes: with ``steps`` [S], one plane
    ``steps / mission_steps`` everywhere; then with ``fields`` [S, 2, H, W],
    those two."""
    more = [obs]
    if steps is not None:
        more.append(np.broadcast_to((np.asarray(steps, np.float32) / mission_steps)[:, None, None, None],
                                    (len(obs), 1, *obs.shape[2:])))
    if fields is not None:
        more.append(np.asarray(fields, np.float32))
    return np.concatenate(more, axis=1)


def agreement(moves: np.ndarray, labels: np.ndarray) -> float:
    """The share of labelled (state, boat) pairs (``labels`` ≥ 0) whose move
    is the label; NaN when none is labelled."""
    has = labels >= 0
    return float((moves == labels)[has].mean()) if has.any() else float("nan")


def collect(net: torch.nn.Module, map_dir: str, agents: int, episodes: int, seed: int, iterations: int,
            threads: int = 1, epsilon: float = 0.0, longer: int = 0, view: str = "shared", mission_steps: int = 30):
    """Plays ``episodes`` episodes of ``firmware_sim evaluate --seed
    seed`` with ``net`` (its Q-values through the conflict rule; with
    ``epsilon``, that share of the boats' moves replaced by a random legal
    one, drawn from ``seed``, after labelling) and labels every state with
    the planner at ``iterations`` offered the net's move. With ``longer``,
    also the planner at that many iterations, offered the same move
    (``None`` otherwise). Returns (Labelled, the longer teacher's labels)."""
    if iterations < 1 or longer < 0 or not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"iterations {iterations}, longer {longer}, epsilon {epsilon}: expected iterations ≥ 1, "
                         f"longer ≥ 0, epsilon in [0, 1]")
    rng = np.random.default_rng(seed)
    env = _env.BatchEnv(map_dir, agents, episodes, seed, view=view, mission_steps=mission_steps)
    obs, done = env.observe(), []
    rows: list[tuple] = []
    t = 0
    with torch.no_grad():
        while not done:
            q = net(torch.from_numpy(obs)).numpy()
            moves = env.decide(np.ascontiguousarray(q, dtype=np.float32))
            labels, values = env.plan_fleet(iterations, threads, values=True, first=moves)
            far = env.plan_fleet(longer, threads, first=moves) if longer else None
            rows.append((obs.copy(), moves.copy(), labels, values, far, np.full(len(obs), t, np.int64),
                         env.fields()))
            explore = rng.random(moves.shape) < epsilon
            acted = np.where(explore, random_legal(rng, env.legal_moves()), moves)
            # Where the conflict rule stays, the raw argmax, as in training.
            acted = np.where(acted == ACTIONS, q.argmax(axis=2), acted).astype(np.int64)
            obs, _, _, done = env.step(acted)
            t += 1

    def stack(k):
        return np.concatenate([r[k] for r in rows])

    def label(x):
        return np.where(x == ACTIONS, -1, x).astype(np.int64)

    data = Labelled(stack(0), stack(1).astype(np.int64), label(stack(2)), stack(3).astype(np.float32), stack(5),
                    stack(6))
    return data, (label(stack(4)) if longer else None)


def report(data: Labelled, far: np.ndarray | None) -> dict:
    """The agreement of the net with its teacher, of the teacher with the
    longer teacher (when asked), and what the net's other moves cost in
    the teacher's values: the gap V(label) − V(move) where both are known."""
    moves, labels = data.moves, data.labels
    has = labels >= 0
    differ = has & (moves != labels) & (moves < ACTIONS)
    k, i = np.nonzero(differ)
    gaps = data.values[k, i, labels[k, i]] - data.values[k, i, moves[k, i]]
    gaps = gaps[~np.isnan(gaps)]
    row = {
        "states": int(len(moves)),
        "labelled": int(has.sum()),
        "net_vs_teacher": agreement(moves, labels),
        "gap_median": float(np.median(gaps)) if len(gaps) else float("nan"),
        "gap_mean": float(gaps.mean()) if len(gaps) else float("nan"),
        "gap_over_0.5": float((gaps > 0.5).mean()) if len(gaps) else float("nan"),
    }
    if far is not None:
        both = has & (far >= 0)
        row["teacher_vs_longer"] = agreement(labels, np.where(both, far, -1))
        row["net_vs_longer"] = agreement(moves, far)
    return row


def greedy_agreement(net: torch.nn.Module, data: Labelled, batch: int = 1024) -> float:
    """The agreement of ``net``'s raw argmax with the labels of ``data``."""
    with torch.no_grad():
        q = torch.cat([net(torch.from_numpy(data.obs[i:i + batch])) for i in range(0, len(data.obs), batch)])
    return agreement(q.argmax(dim=2).numpy(), data.labels)


def fit(net: torch.nn.Module, train: Labelled, held_out: Labelled, epochs: int, lr: float = 1e-3,
        batch: int = 128, seed: int = 0, log=print) -> torch.nn.Module:
    """``net`` fitted in place to ``train``'s labels by cross-entropy over
    its Q-values (``epochs`` passes, step size ``lr`` on a cosine schedule
    to 0, Adam, batches drawn from ``seed``); logs the agreement of its raw
    argmax with the labels of ``train`` and ``held_out`` as a dict, before
    the first epoch (epoch 0) and after each. Returns ``net``."""
    if epochs < 1 or lr <= 0 or batch < 1:
        raise ValueError(f"epochs {epochs}, lr {lr}, batch {batch}: expected ≥ 1, > 0, ≥ 1")
    gen = torch.Generator().manual_seed(seed)
    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    obs, labels = torch.from_numpy(train.obs), torch.from_numpy(train.labels)
    start = time.monotonic()

    def measure(epoch):
        log({"epoch": epoch, "train": greedy_agreement(net, train), "held_out": greedy_agreement(net, held_out),
             "wall_s": round(time.monotonic() - start, 1)})

    measure(0)
    for epoch in range(epochs):
        for group in opt.param_groups:
            group["lr"] = lr * 0.5 * (1.0 + np.cos(np.pi * epoch / epochs))
        order = torch.randperm(len(obs), generator=gen)
        for i in range(0, len(obs), batch):
            idx = order[i:i + batch]
            has = labels[idx] >= 0
            if not bool(has.any()):
                continue
            loss = F.cross_entropy(net(obs[idx])[has], labels[idx][has])
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
        measure(epoch + 1)
    return net


def fresh_net(cfg: TrainConfig, filters: int, conv_layers: int, dilations: str, more_planes: int = 0,
              seed: int = 0) -> torch.nn.Module:
    """A new field-trunk net for ``cfg``'s map and fleet, of that size,
    its weights drawn from ``seed``; with ``more_planes``, a
    :class:`PlanesFieldQNet` fed the image and that many more planes
    (:func:`with_planes`)."""
    torch.manual_seed(seed)
    info = _env.map_info(cfg.map_dir)
    if not more_planes:
        sized = dataclasses.replace(cfg, trunk="field", filters=filters, conv_layers=conv_layers, dilations=dilations)
        return make_net(sized, (3, info["rows"], info["cols"]))
    return PlanesFieldQNet(3 + more_planes, info["rows"], info["cols"], cfg.agents, _env.contract()["agent_colours"],
                           filters=filters, layers=conv_layers, dilations=_dilations(dilations))


#: The config keys a fitted run's summary records: what made the net and
#: what its recorded evaluation was made with.
_MADE_BY = ("agents", "algorithm", "seed", "batteries", "filters", "hidden", "trunk", "conv_layers",
            "dilations", "mission_steps", "failure_probability", "eval_episodes", "eval_seed", "threads")


def save_run(net: torch.nn.Module, run_dir: str, cfg: TrainConfig, fitting: dict, eval_r_mean: float,
             wall_s: float) -> Path:
    """Writes ``net``, fitted to a teacher's labels, as a run folder that
    ``train --init-from RUN/best.pt`` and ``export --run-dir RUN`` read:
    ``best.pt``, ``config.json`` (``cfg``: its trunk, map and fleet) and
    ``summary.json``. The summary counts no training episodes or TD steps
    of its own (the labelled episodes were played by another net, named in
    ``fitting`` with how it was fitted, whose own training is not counted
    here) and the whole command's wall time, labelling included; its
    evaluation is ``eval_r_mean`` on ``cfg``'s evaluation episodes."""
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), run / "best.pt")
    written = dataclasses.asdict(dataclasses.replace(cfg, run_dir=str(run)))
    (run / "config.json").write_text(json.dumps(written, indent=2))
    # Only what made the net: the fit had no episodes, step sizes or ε of
    # its own to record (``fitting`` holds how it was made).
    made = {k: v for k, v in written.items() if k in _MADE_BY}
    summary = {
        **run_identity(cfg),
        "episodes": 0,
        "wall_time_s": round(wall_s, 1),
        "gradient_steps": 0,
        "env_steps": 0,
        "network_updates": 0,
        "best_eval_mean_reward": round(float(eval_r_mean), 4),
        "best_eval_episode": 0,
        "eval_seed": cfg.eval_seed,
        "fitted_to_labels": fitting,
        "hyperparameters": made,
    }
    (run / "summary.json").write_text(json.dumps(summary, indent=2))
    return run
