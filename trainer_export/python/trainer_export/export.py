"""ONNX export with the model contract (``docs/model-contract.md``) and the
golden vectors next to the model."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import onnx
import torch

from . import CONTRACT_VERSION, _env, golden

#: ONNX opset of every export.
OPSET = 17


def metadata(net: torch.nn.Module, map_dir: str, agents: int, summary: dict, mission_steps: int) -> dict[str, str]:
    """The ``metadata_props`` of an exported policy, all values strings."""
    info = _env.map_info(map_dir)
    contract = _env.contract()
    per_boat = net.input_layout == "per_boat"
    return {
        "contract_version": str(CONTRACT_VERSION),
        "observation_encoding": contract["ego_encoding" if per_boat else "shared_encoding"],
        "observation_version": str(contract["ego_encoding_version" if per_boat else "shared_encoding_version"]),
        "input_layout": "per_boat" if per_boat else "shared",
        "grid_rows": str(info["rows"]),
        "grid_cols": str(info["cols"]),
        "map_name": info["name"],
        "map_fingerprint": info["fingerprint"],
        "agents": str(agents),
        "action_order": contract["action_order"],
        "max_idleness": str(mission_steps),
        "architecture": net.architecture,
        "training": json.dumps(summary, sort_keys=True),
    }


def export_onnx(net: torch.nn.Module, path: str | Path, input_shape: tuple[int, ...], props: dict[str, str]) -> None:
    """Writes ``net`` as ONNX (opset 17, dynamic batch; the TorchScript
    exporter, which tract reads well): input ``state`` f32 ``[batch,
    *input_shape]``, output ``q`` f32 ``[batch, agents, 8]``, with ``props``
    as ``metadata_props``."""
    net = net.eval()
    dummy = torch.zeros(1, *input_shape)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(net, (dummy,), str(path), input_names=["state"], output_names=["q"],
                          dynamic_axes={"state": {0: "batch"}, "q": {0: "batch"}}, opset_version=OPSET,
                          dynamo=False)
    model = onnx.load(str(path))
    del model.metadata_props[:]
    for k, v in sorted(props.items()):
        entry = model.metadata_props.add()
        entry.key, entry.value = k, v
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def rollout_observations(net: torch.nn.Module, map_dir: str, agents: int, count: int, seed: int,
                         view: str, batteries: bool, epsilon: float = 0.1) -> np.ndarray:
    """``count`` observations from real rollouts of ``net`` (epsilon-greedy
    so the states vary), several episodes at once."""
    episodes = 16
    env = _env.BatchEnv(map_dir, agents, episodes, seed, batteries=batteries, view=view)
    rng = np.random.default_rng(seed)
    obs = env.observe()
    seen = []
    with torch.no_grad():
        while sum(len(o) for o in seen) < count:
            seen.append(obs.copy())
            greedy = net(torch.from_numpy(obs)).argmax(dim=2).numpy()
            explore = rng.random(greedy.shape) < epsilon
            actions = np.where(explore, rng.integers(0, 8, size=greedy.shape), greedy).astype(np.int64)
            obs, _, _, _ = env.step(actions)
    return np.concatenate(seen)[:count]


def write_golden(net: torch.nn.Module, model_path: str | Path, golden_path: str | Path, map_dir: str, agents: int,
                 view: str, batteries: bool, seed: int, rollout: int = 256, random: int = 32) -> None:
    """Golden vectors: ``rollout`` real observations and ``random`` uniform
    ones, with the network's Q-values."""
    real = rollout_observations(net, map_dir, agents, rollout, seed, view, batteries)
    rng = np.random.default_rng(seed + 1)
    noise = rng.random((random, *real.shape[1:]), dtype=np.float32)
    inputs = np.concatenate([real, noise]).astype(np.float32)
    with torch.no_grad():
        outputs = net.eval()(torch.from_numpy(inputs)).numpy()
    golden.write(golden_path, model_path, inputs, outputs, rollout, f"pytorch {torch.__version__}", seed)


def export_policy(net: torch.nn.Module, out_dir: str | Path, name: str, map_dir: str, agents: int, summary: dict,
                  batteries: bool = False, mission_steps: int = 30, seed: int = 0) -> tuple[Path, Path]:
    """``out_dir/name.onnx`` and ``out_dir/name.golden``; returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    per_boat = net.input_layout == "per_boat"
    info = _env.map_info(map_dir)
    image = (3, info["rows"], info["cols"])
    input_shape = (agents, *image) if per_boat else image
    model_path = out / f"{name}.onnx"
    golden_path = out / f"{name}.golden"
    export_onnx(net, model_path, input_shape, metadata(net, map_dir, agents, summary, mission_steps))
    write_golden(net, model_path, golden_path, map_dir, agents, "per_boat" if per_boat else "shared", batteries, seed)
    return model_path, golden_path
