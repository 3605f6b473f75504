#!/usr/bin/env python3
"""An independent numpy LLaMA forward pass, the reference for tests/model/world_model_test.cpp.

Reads a Hugging Face folder (config.json + model.safetensors or a sharded index) with its own
safetensors parser, runs the decoder in float64 and writes the logits (T, V) as .npy.
Written from the LLaMA definition (FACTS.md section 8), not from the C++ code:
RMSNorm, half-split RoPE with optional "llama3" scaling, grouped-query attention, SwiGLU.

The attention rule between row i and key j (docs/MODEL.md "World model"):
    allowed = (j <= i or (spatial and block_i >= 0 and block_i == block_j))
              and (not query_j or block_i == block_j)

usage: llama_reference.py MODEL_DIR SEQUENCE.json OUT.npy
SEQUENCE.json: {"ids": [...], "positions": [...], "block": [...], "query": [...], "spatial": bool}
"""
import json
import math
import os
import struct
import sys

import numpy as np


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    body = data[8 + n :]
    out = {}
    for name, entry in header.items():
        if name == "__metadata__":
            continue
        begin, end = entry["data_offsets"]
        raw = body[begin:end]
        shape = entry["shape"]
        if entry["dtype"] == "F32":
            a = np.frombuffer(raw, dtype="<f4").astype(np.float64)
        elif entry["dtype"] == "F16":
            a = np.frombuffer(raw, dtype="<f2").astype(np.float64)
        elif entry["dtype"] == "BF16":
            # bf16 is the top half of a float32.
            u = np.frombuffer(raw, dtype="<u2").astype(np.uint32) << 16
            a = u.view(np.float32).astype(np.float64)
        else:
            raise ValueError(f"{path}: {name}: dtype {entry['dtype']}")
        out[name] = a.reshape(shape)
    return out


def read_checkpoint(folder):
    index = os.path.join(folder, "model.safetensors.index.json")
    if os.path.exists(index):
        with open(index) as f:
            files = sorted(set(json.load(f)["weight_map"].values()))
        weights = {}
        for name in files:
            weights.update(read_safetensors(os.path.join(folder, name)))
        return weights
    return read_safetensors(os.path.join(folder, "model.safetensors"))


def inverse_frequencies(cfg, hd):
    theta = cfg.get("rope_theta", 10000.0)
    inv = np.array([theta ** (-(2.0 * i) / hd) for i in range(hd // 2)])
    rs = cfg.get("rope_scaling")
    if rs and rs.get("rope_type", rs.get("type")) == "llama3":
        factor, low, high = rs["factor"], rs["low_freq_factor"], rs["high_freq_factor"]
        orig = rs["original_max_position_embeddings"]
        out = []
        for f in inv:
            wavelength = 2 * math.pi / f
            if wavelength < orig / high:
                out.append(f)
            elif wavelength > orig / low:
                out.append(f / factor)
            else:
                smooth = (orig / wavelength - low) / (high - low)
                out.append((1 - smooth) * f / factor + smooth * f)
        inv = np.array(out)
    return inv


def rms_norm(x, w, eps):
    return w * (x / np.sqrt(np.mean(x * x, axis=-1, keepdims=True) + eps))


def rope(x, positions, inv):
    # x (H, T, hd); the two halves rotate as pairs (i, i + hd/2).
    half = x.shape[-1] // 2
    angles = positions[:, None] * inv[None, :]  # (T, hd/2)
    cos, sin = np.cos(angles), np.sin(angles)
    x1, x2 = x[..., :half], x[..., half:]
    return np.concatenate([x1 * cos - x2 * sin, x2 * cos + x1 * sin], axis=-1)


def allowed_mask(block, query, spatial):
    T = len(block)
    m = np.zeros((T, T), dtype=bool)
    for i in range(T):
        for j in range(T):
            same = block[i] >= 0 and block[i] == block[j]
            visible = j <= i or (spatial and same)
            m[i, j] = visible and (not query[j] or same)
    return m


def forward(cfg, w, seq):
    d = cfg["hidden_size"]
    H = cfg["num_attention_heads"]
    Hkv = cfg.get("num_key_value_heads", H)
    hd = cfg.get("head_dim") or d // H
    eps = cfg.get("rms_norm_eps", 1e-6)
    ids = np.array(seq["ids"])
    positions = np.array(seq["positions"], dtype=np.float64)
    mask = allowed_mask(seq["block"], seq["query"], seq["spatial"])
    inv = inverse_frequencies(cfg, hd)
    x = w["model.embed_tokens.weight"][ids]  # (T, d)
    T = len(ids)
    for layer in range(cfg["num_hidden_layers"]):
        p = f"model.layers.{layer}."
        h = rms_norm(x, w[p + "input_layernorm.weight"], eps)
        q = (h @ w[p + "self_attn.q_proj.weight"].T).reshape(T, H, hd).transpose(1, 0, 2)
        k = (h @ w[p + "self_attn.k_proj.weight"].T).reshape(T, Hkv, hd).transpose(1, 0, 2)
        v = (h @ w[p + "self_attn.v_proj.weight"].T).reshape(T, Hkv, hd).transpose(1, 0, 2)
        q, k = rope(q, positions, inv), rope(k, positions, inv)
        out = np.zeros((H, T, hd))
        for head in range(H):
            kv = head // (H // Hkv)
            s = q[head] @ k[kv].T / math.sqrt(hd)
            s = np.where(mask, s, -np.inf)
            s = np.exp(s - s.max(axis=-1, keepdims=True))
            s /= s.sum(axis=-1, keepdims=True)
            out[head] = s @ v[kv]
        x = x + out.transpose(1, 0, 2).reshape(T, H * hd) @ w[p + "self_attn.o_proj.weight"].T
        h = rms_norm(x, w[p + "post_attention_layernorm.weight"], eps)
        gate = h @ w[p + "mlp.gate_proj.weight"].T
        up = h @ w[p + "mlp.up_proj.weight"].T
        silu = gate / (1 + np.exp(-gate))
        x = x + (silu * up) @ w[p + "mlp.down_proj.weight"].T
    x = rms_norm(x, w["model.norm.weight"], eps)
    head = w.get("lm_head.weight", w["model.embed_tokens.weight"])
    return x @ head.T


def main():
    folder, seq_path, out_path = sys.argv[1:4]
    with open(os.path.join(folder, "config.json")) as f:
        cfg = json.load(f)
    with open(seq_path) as f:
        seq = json.load(f)
    w = read_checkpoint(folder)
    np.save(out_path, forward(cfg, w, seq).astype(np.float64))


if __name__ == "__main__":
    main()
