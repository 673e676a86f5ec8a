"""Greedy (epsilon = 0) evaluation of a network, episode for episode the same
episodes as ``firmware_sim evaluate --seed S`` (environment k of the batch is
seeded ``episode_seed(S, k)``)."""

from __future__ import annotations

import numpy as np
import torch

from . import _env


class OnnxPolicy(torch.nn.Module):
    """An exported model run by ONNX Runtime, usable wherever a net is."""

    def __init__(self, path: str):
        super().__init__()
        import onnx
        import onnxruntime as ort

        self.props = {p.key: p.value for p in onnx.load(path, load_external_data=False).metadata_props}
        self.session = ort.InferenceSession(path, providers=["CPUExecutionProvider"])

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.session.run(["q"], {"state": state.numpy()})[0])

    def repo_map_dir(self) -> str:
        """The model's map folder in this repository (``maps/<map_name>``)."""
        from pathlib import Path

        return str(Path(__file__).resolve().parents[3] / "maps" / self.props["map_name"])


def evaluate(net: torch.nn.Module, map_dir: str, agents: int, episodes: int = 100, seed: int = 0,
             batteries: bool = False, view: str = "shared", mission_steps: int = 30,
             decode: str = "deconflict", planes=None) -> dict:
    """The Table-3 row of ``net`` over ``episodes`` episodes.

    ``decode="deconflict"`` (default) turns Q-values into moves as the boats
    do (the environment's one conflict rule: in id order, each boat's best
    legal move that cannot collide with what is already decided, else stay);
    ``decode="argmax"`` takes each head's raw argmax, as the paper's
    evaluation did. ``planes(obs, t, env)``, when given, is what the net is
    fed at mission step t instead of the image ``obs`` (``env``: the
    ``BatchEnv`` played)."""
    if decode not in ("deconflict", "argmax"):
        raise ValueError(f"decode {decode!r}: expected 'deconflict' or 'argmax'")
    env = _env.BatchEnv(map_dir, agents, episodes, seed, batteries=batteries, view=view, mission_steps=mission_steps)
    obs = env.observe()
    done = []
    t = 0
    net.eval()
    with torch.no_grad():
        while not done:
            q = net(torch.from_numpy(obs if planes is None else planes(obs, t, env)))
            t += 1
            if decode == "argmax":
                actions = q.argmax(dim=2).numpy().astype(np.int64)
            else:
                actions = env.decide(np.ascontiguousarray(q.numpy(), dtype=np.float32))
            obs, _, _, finished = env.step(actions)
            done = finished
    net.train()
    r = np.array([f[1] for f in done], np.float64)
    mu = np.array([f[2] for f in done], np.float64)
    return {
        "episodes": len(done),
        "r_max": float(r.max()),
        "r_mean": float(r.mean()),
        "r_std": float(r.std(ddof=1)) if len(r) > 1 else 0.0,
        "mu_min": float(mu.min()),
        "mu_mean": float(mu.mean()),
        "collisions_per_episode": float(np.mean([f[3] for f in done])),
        "illegal_per_episode": float(np.mean([f[4] for f in done])),
    }
