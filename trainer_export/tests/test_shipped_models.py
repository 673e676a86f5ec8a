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
