"""lakepatrol trainer_export: the seed paper's trainers (DDQL, dueling, IDQL)
in PyTorch over the Rust simulator (``trainer_export._env``), and ONNX export
with the model contract and golden vectors. See ``docs/model-contract.md``."""

__all__ = ["CONTRACT_VERSION"]

#: Version of the model contract written into every exported model.
CONTRACT_VERSION = 1
