"""GATv2 attention over a target's incoming edges as one fused numba pass (forward and backward).

``networks.gatv2``'s eager version makes about fifteen passes over (edges x heads x channels)
tensors per layer and keeps most of them for autograd; training is memory-bound on them.
Here each edge is visited a few times in a loop and nothing per channel is stored: the
backward recomputes ``x_i + x_j + W_e e`` from the inputs. Same formula as PyG's
``GATv2Conv`` (LeakyReLU, softmax over the target's edges with the max subtracted and
+1e-16, alpha-weighted sum of the sources' x_j); ``tests/policy/model/test_fused.py``
compares outputs and gradients with the eager version and with ``GATv2Conv.forward``.
"""

from __future__ import annotations

import numba
import numpy as np
import torch
from torch import Tensor

# Reassociated float sums (vectorized reductions); no "finite only" flags: max starts at -inf.
_FAST = {"reassoc", "contract", "nsz", "arcp"}


@numba.njit(cache=True, fastmath=_FAST)
def _forward(x_l, x_r, attr, w_e, att, heads, src, dst, dst_r, solo_src, solo_dst, slope,
             n):  # pragma: no cover - jitted
    # Heads and channels flattened: row k = h * ch + c, so the inner loops run over all
    # heads * ch values of an edge at once (vectorized), then sum per head.
    e_n, width, d_n = src.shape[0], x_l.shape[1], attr.shape[1]
    ch = width // heads
    score = np.empty((e_n, heads), np.float32)
    top = np.full((n, heads), -np.inf, np.float32)
    z = np.empty(width, np.float32)
    for e in range(e_n):
        i, j, r = dst[e], src[e], dst_r[e]
        for k in range(width):
            z[k] = x_l[j, k] + x_r[r, k]
        for d in range(d_n):
            for k in range(width):
                z[k] += w_e[k, d] * attr[e, d]
        for k in range(width):
            z[k] = (z[k] if z[k] > 0 else z[k] * slope) * att[k]
        for h in range(heads):
            acc = np.float32(0.0)
            for c in range(h * ch, (h + 1) * ch):
                acc += z[c]
            score[e, h] = acc
            if acc > top[i, h]:
                top[i, h] = acc
    den = np.zeros((n, heads), np.float32)
    for e in range(e_n):
        i = dst[e]
        for h in range(heads):
            w = np.exp(score[e, h] - top[i, h])
            score[e, h] = w
            den[i, h] += w
    out = np.zeros((n, width), np.float32)
    a_k = np.empty(width, np.float32)
    for e in range(e_n):
        i, j = dst[e], src[e]
        for h in range(heads):
            a = score[e, h] / (den[i, h] + np.float32(1e-16))
            score[e, h] = a
            a_k[h * ch:(h + 1) * ch] = a
        for k in range(width):
            out[i, k] += a_k[k] * x_l[j, k]
    for e in range(solo_src.shape[0]):
        out[solo_dst[e]] = x_l[solo_src[e]]
    return out, score


@numba.njit(cache=True, fastmath=_FAST)
def _backward(grad, x_l, x_r, attr, w_e, att, heads, src, dst, dst_r, solo_src, solo_dst,
              alpha, slope):  # pragma: no cover - jitted
    e_n, width, d_n = src.shape[0], x_l.shape[1], attr.shape[1]
    n, ch = x_l.shape[0], width // heads
    g_xl = np.zeros_like(x_l)
    g_xr = np.zeros_like(x_r)
    for e in range(solo_src.shape[0]):
        g_xl[solo_src[e]] += grad[solo_dst[e]]
    g_we = np.zeros_like(w_e)
    g_att = np.zeros_like(att)
    g_alpha = np.empty((e_n, heads), np.float32)
    dot = np.zeros((n, heads), np.float32)
    tmp = np.empty(width, np.float32)
    a_k = np.empty(width, np.float32)
    for e in range(e_n):
        i, j = dst[e], src[e]
        for h in range(heads):
            a_k[h * ch:(h + 1) * ch] = alpha[e, h]
        for k in range(width):
            tmp[k] = grad[i, k] * x_l[j, k]
        for k in range(width):
            g_xl[j, k] += a_k[k] * grad[i, k]
        for h in range(heads):
            acc = np.float32(0.0)
            for c in range(h * ch, (h + 1) * ch):
                acc += tmp[c]
            g_alpha[e, h] = acc
            dot[i, h] += alpha[e, h] * acc
    for e in range(e_n):
        i, j, r = dst[e], src[e], dst_r[e]
        for h in range(heads):
            a_k[h * ch:(h + 1) * ch] = alpha[e, h] * (g_alpha[e, h] - dot[i, h])
        for k in range(width):  # separate plain loops: each one vectorizes
            tmp[k] = x_l[j, k] + x_r[r, k]
        for d in range(d_n):
            for k in range(width):
                tmp[k] += w_e[k, d] * attr[e, d]
        for k in range(width):
            g_s = a_k[k] * (np.float32(1.0) if tmp[k] > 0 else slope)
            g_att[k] += g_s * tmp[k]
            tmp[k] = g_s * att[k]
        for k in range(width):
            g_xl[j, k] += tmp[k]
        for k in range(width):
            g_xr[r, k] += tmp[k]
        for d in range(d_n):
            for k in range(width):
                g_we[k, d] += tmp[k] * attr[e, d]
    return g_xl, g_xr, g_we, g_att


def _np(t: Tensor) -> np.ndarray:
    return t.detach().contiguous().numpy()


class FusedAttention(torch.autograd.Function):
    """(out (n, heads, ch), alpha (E, heads)): attention over the edges ``src -> dst`` plus
    the single-edge targets ``solo_dst`` (out = x_l[solo_src]); zero at nodes with neither.
    ``x_r`` holds the target projections only, row ``dst_r[e]`` for edge e; ``w_e`` is
    ``lin_edge.weight`` (heads * ch, edge_dim)."""

    @staticmethod
    def forward(ctx, x_l: Tensor, x_r: Tensor, attr: Tensor, w_e: Tensor, att: Tensor,
                edges: tuple[Tensor, ...], slope: float) -> tuple[Tensor, Tensor]:
        n, heads, ch = x_l.shape
        arrays = [_np(t) for t in (x_l.reshape(n, -1), x_r.reshape(x_r.shape[0], -1), attr,
                                   w_e, att.reshape(-1))]
        idx = tuple(_np(t) for t in edges)
        out, alpha = _forward(*arrays, heads, *idx, np.float32(slope), n)
        alpha_t = torch.from_numpy(alpha)
        ctx.arrays, ctx.idx, ctx.slope, ctx.heads = arrays, idx, slope, heads
        ctx.shapes = (x_l.shape, x_r.shape, att.shape)
        ctx.save_for_backward(alpha_t)
        ctx.mark_non_differentiable(alpha_t)
        return torch.from_numpy(out).view(n, heads, ch), alpha_t

    @staticmethod
    def backward(ctx, grad: Tensor, _unused: Tensor):
        (alpha,) = ctx.saved_tensors
        s_l, s_r, s_att = ctx.shapes
        g_xl, g_xr, g_we, g_att = _backward(_np(grad).reshape(s_l[0], -1), *ctx.arrays,
                                            ctx.heads, *ctx.idx, alpha.numpy(),
                                            np.float32(ctx.slope))
        return (torch.from_numpy(g_xl).view(s_l), torch.from_numpy(g_xr).view(s_r), None,
                torch.from_numpy(g_we), torch.from_numpy(g_att).view(s_att), None, None)


def usable(*tensors: Tensor) -> bool:
    """The fused pass takes float32 CPU tensors only (others use the eager formula)."""
    return all(t.dtype == torch.float32 and t.device.type == "cpu" for t in tensors)
