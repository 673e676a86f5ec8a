"""Every shipped model in models/ keeps the model contract and ONNX Runtime
reproduces its golden vectors."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest

from trainer_export import _env, golden

REPO = Path(__file__).resolve().parents[2]
MODELS = sorted((REPO / "models").glob("*.onnx"))
CLOSE_ABS = 1e-4


def test_models_are_shipped():
    assert MODELS, "models/ holds no .onnx file"


@pytest.mark.parametrize("model", MODELS, ids=lambda p: p.stem)
def test_shipped_model_keeps_the_contract(model: Path):
    m = onnx.load(str(model))
    props = {p.key: p.value for p in m.metadata_props}
    info = _env.map_info(str(REPO / "maps" / props["map_name"]))
    assert props["contract_version"] == "1"
    assert props["map_fingerprint"] == info["fingerprint"]
    assert (int(props["grid_rows"]), int(props["grid_cols"])) == (info["rows"], info["cols"])
    assert props["action_order"] == _env.contract()["action_order"]
    training = json.loads(props["training"])
    assert training["agents"] == int(props["agents"])
    gold = model.with_suffix(".golden")
    header, inputs, outputs = golden.read(gold)
    assert header["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()
    assert header["rollout_count"] >= 256
    got = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"]).run(["q"], {"state": inputs})[0]
    assert np.abs(got - outputs).max() <= CLOSE_ABS


@pytest.mark.parametrize("name", ["ddql_n3", "idql_n3"])
def test_tract_in_the_simulator_and_onnxruntime_in_python_play_the_same_episodes(name):
    """The same 20 episodes (seed 0) through two runtimes and two front ends:
    firmware_sim with tract, and the binding with ONNX Runtime."""
    import os
    import subprocess

    from trainer_export.evaluate import OnnxPolicy, evaluate

    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    sim = os.environ.get("LAKEPATROL_FIRMWARE_SIM", str(target / "debug" / "firmware_sim"))
    model = REPO / "models" / f"{name}.onnx"
    out = subprocess.run([sim, "evaluate", "--agents", "3", "--policy", str(model), "--episodes", "20",
                          "--seed", "0", "--json"], check=True, capture_output=True).stdout
    rust = json.loads(out)
    net = OnnxPolicy(str(model))
    py = evaluate(net, str(REPO / "maps" / "ypacarai_14x10"), 3, 20, 0, view=net.props["input_layout"])
    assert py["r_mean"] == pytest.approx(rust["r_mean"], abs=1e-4)
    assert py["mu_mean"] == pytest.approx(rust["mu_mean"], abs=1e-4)
