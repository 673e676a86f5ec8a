"""Golden vectors: observations and the training framework's Q-values, in a
small binary file Rust reads without Python (``docs/model-contract.md``).

Layout (all little-endian)::

    8 bytes   magic b"LPGOLD01"
    4 bytes   u32 header length H
    H bytes   JSON header (UTF-8)
    then      inputs  f32 [count, *input_shape]
    then      outputs f32 [count, *output_shape]

Header keys: ``format`` ("lakepatrol-golden"), ``version`` (1),
``model_sha256`` (hex SHA-256 of the ONNX file the outputs belong to),
``input_shape`` and ``output_shape`` (per sample, without the batch axis),
``count``, ``rollout_count`` (the first ones, from real rollouts),
``random_count`` (the rest, uniform random images), ``producer``
(e.g. "pytorch 2.15.0"), ``seed``.
"""

from __future__ import annotations

import hashlib
import json
import struct
from pathlib import Path

import numpy as np

MAGIC = b"LPGOLD01"


def sha256_file(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write(path: str | Path, model_path: str | Path, inputs: np.ndarray, outputs: np.ndarray,
          rollout_count: int, producer: str, seed: int) -> None:
    inputs = np.ascontiguousarray(inputs, dtype="<f4")
    outputs = np.ascontiguousarray(outputs, dtype="<f4")
    header = {
        "format": "lakepatrol-golden",
        "version": 1,
        "model_sha256": sha256_file(model_path),
        "input_shape": list(inputs.shape[1:]),
        "output_shape": list(outputs.shape[1:]),
        "count": int(inputs.shape[0]),
        "rollout_count": int(rollout_count),
        "random_count": int(inputs.shape[0] - rollout_count),
        "producer": producer,
        "seed": int(seed),
    }
    blob = json.dumps(header, sort_keys=True).encode()
    with open(path, "wb") as f:
        f.write(MAGIC)
        f.write(struct.pack("<I", len(blob)))
        f.write(blob)
        f.write(inputs.tobytes())
        f.write(outputs.tobytes())


def read(path: str | Path) -> tuple[dict, np.ndarray, np.ndarray]:
    data = Path(path).read_bytes()
    if data[:8] != MAGIC:
        raise ValueError(f"{path}: not a lakepatrol golden file (bad magic)")
    (n,) = struct.unpack("<I", data[8:12])
    header = json.loads(data[12:12 + n])
    count = header["count"]
    ins = int(np.prod(header["input_shape"])) * count
    outs = int(np.prod(header["output_shape"])) * count
    body = np.frombuffer(data[12 + n:], dtype="<f4")
    if body.size != ins + outs:
        raise ValueError(f"{path}: body has {body.size} values, header says {ins + outs}")
    inputs = body[:ins].reshape(count, *header["input_shape"])
    outputs = body[ins:].reshape(count, *header["output_shape"])
    return header, inputs, outputs
