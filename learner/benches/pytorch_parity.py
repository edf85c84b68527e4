"""Loads a checkpoint's safetensors into the PyTorch modules of pytorch_step.py and
compares their outputs with what candle computed (examples/net_outputs.rs).

    cargo run --example net_outputs -p hri-learner -- CKPT_DIR DATASET_DIR 20 /tmp/parity
    VENV/bin/python learner/benches/pytorch_parity.py CKPT_DIR /tmp/parity

The safetensors files are read with a few lines of numpy (no extra package):
an 8-byte little-endian header length, a JSON header, then raw tensors. The
module attribute names of pytorch_step.py are the tensor names of the files,
so `load_state_dict(strict=True)` checks that every name and shape matches.
"""

import json
import os
import struct
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(__file__))
from pytorch_step import Pnet, Qnet, trunk_side  # noqa: E402


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    body = data[8 + n :]
    meta = header.pop("__metadata__", {})
    tensors = {}
    for name, info in header.items():
        assert info["dtype"] == "F32", (name, info["dtype"])
        a, b = info["data_offsets"]
        tensors[name] = torch.from_numpy(np.frombuffer(body[a:b], dtype="<f4").copy()).reshape(info["shape"])
    return meta, tensors


def main():
    ckpt, dump = sys.argv[1], sys.argv[2]
    out = json.load(open(os.path.join(dump, "outputs.json")))
    size = out["frame_size"]
    flat = 32 * trunk_side(size) ** 2
    qmeta, qt = read_safetensors(os.path.join(ckpt, "qnet.safetensors"))
    pmeta, pt = read_safetensors(os.path.join(ckpt, "pnet.safetensors"))
    qnet, pnet = Qnet(flat), Pnet(flat)
    qnet.load_state_dict(qt, strict=True)
    pnet.load_state_dict(pt, strict=True)
    print(f"loaded {qmeta} and {pmeta} into torch modules (strict)")
    steps = len(out["steps"])
    plane = 8 * size * size
    inputs = np.fromfile(os.path.join(dump, "inputs.u8"), dtype=np.uint8).reshape(steps, 2, 8, size, size)
    actions = np.fromfile(os.path.join(dump, "actions.u8"), dtype=np.uint8)
    assert inputs.size == steps * 2 * plane
    worst = {"q_gray": 0.0, "q_depth": 0.0, "pnet": 0.0}
    with torch.no_grad():
        g = torch.from_numpy(inputs[:, 0].astype(np.float32) / 255.0)
        d = torch.from_numpy(inputs[:, 1].astype(np.float32) / 255.0)
        onehot = torch.nn.functional.one_hot(torch.from_numpy(actions.astype(np.int64)), 4).float()
        ours = {
            "q_gray": qnet.gray(g),
            "q_depth": qnet.depth(d),
            "pnet": torch.sigmoid(pnet(g, onehot)),
        }
    for i, row in enumerate(out["steps"]):
        for k in worst:
            diff = (ours[k][i] - torch.tensor(row[k])).abs().max().item()
            worst[k] = max(worst[k], diff)
    scale = {k: ours[k].abs().max().item() for k in ours}
    for k in worst:
        print(f"{k:8s} max |torch - candle| = {worst[k]:.3g} (max |value| {scale[k]:.3g}) over {steps} steps")
    ok = all(v < 1e-4 for v in worst.values())
    print("parity: OK (< 1e-4)" if ok else "parity: FAILED")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
