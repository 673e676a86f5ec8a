"""Hostile model files, made with the real `onnx` package from a shipped
model: `onboard inspect` must refuse each with one line that names what is
wrong (exit 2), never accept it with a shape of tract's choosing.
"""

import subprocess

import onnx
from paths import REPO, onboard_binary

MODEL = REPO / "models" / "ddql_n3.onnx"


def inspect(path):
    return subprocess.run([onboard_binary(), "inspect", str(path)], capture_output=True, text=True)


def test_the_shipped_model_passes_inspect():
    out = inspect(MODEL)
    assert out.returncode == 0, out.stderr
    assert "grid_rows" in out.stdout


def test_a_declared_input_that_contradicts_the_metadata_is_refused(tmp_path):
    model = onnx.load(str(MODEL))
    dims = model.graph.input[0].type.tensor_type.shape.dim
    # The metadata says 14 rows × 10 columns; the graph now declares 10 × 14.
    assert [d.dim_value for d in dims[1:]] == [3, 14, 10]
    dims[2].dim_value, dims[3].dim_value = 10, 14
    path = tmp_path / "transposed.onnx"
    onnx.save(model, str(path))
    out = inspect(path)
    assert out.returncode == 2, out.stdout
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert "the graph declares [" in out.stderr and "gives [batch, 3, 14, 10]" in out.stderr, out.stderr


def test_metadata_a_boat_cannot_hold_is_refused_by_key(tmp_path):
    for key, value, expect in [
        ("grid_rows", "0", "grid_rows"),
        ("grid_cols", "300", "grid_cols"),
        ("grid_rows", "18446744073709551617", "grid_rows"),
        ("max_idleness", "-1", "max_idleness"),
    ]:
        model = onnx.load(str(MODEL))
        for prop in model.metadata_props:
            if prop.key == key:
                prop.value = value
        path = tmp_path / f"{key}.onnx"
        onnx.save(model, str(path))
        out = inspect(path)
        assert out.returncode == 2, (key, value, out.stdout)
        assert expect in out.stderr, (key, value, out.stderr)
