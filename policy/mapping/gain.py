"""Information gain on the grid: how many unknown cells lie within a radius of each cell."""

from __future__ import annotations

import numpy as np


def unknown_within(unknown: np.ndarray, radius: float) -> np.ndarray:
    """(rows, cols) int32: unknown cells whose centre lies within ``radius`` cells of each cell.

    Disc of centre distances sqrt(di^2 + dj^2) <= radius (the cell itself included); cells
    outside the map count as known. One cumulative sum along the rows, then one difference of
    two shifted slices per disc row (2 * floor(radius) + 1 array operations, no loop over
    cells).
    """
    rows, cols = unknown.shape
    r = max(int(np.floor(radius + 1e-9)), 0)
    pad = np.zeros((rows + 2 * r, cols + 2 * r + 1), dtype=np.int32)
    pad[r : r + rows, r + 1 : r + 1 + cols] = unknown
    cs = np.cumsum(pad, axis=1)  # cs[:, k] = sum of pad[:, :k + 1]; pad column 0 is zero
    out = np.zeros((rows, cols), dtype=np.int32)
    for di in range(-r, r + 1):
        w = int(np.floor(np.sqrt(max(radius * radius - di * di, 0.0)) + 1e-9))
        band = cs[r + di : r + di + rows]
        # Map column j is pad column j + r + 1: columns j - w .. j + w of row i + di.
        out += band[:, r + 1 + w : r + 1 + w + cols] - band[:, r - w : r - w + cols]
    return out


_RAY_TABLES: dict[tuple[float, int], tuple] = {}


def _ray_table(radius: float, rays: int) -> tuple:
    """Per ray from a cell centre: the cells it crosses in order, as (di, dj) offsets
    (rays, steps), whether each entry is a cell (padding is not); the entries' order by the
    cell they name and where each named cell's run starts (to OR the rays that reach one
    cell); r = ceil(radius). Only cells whose centre lies within ``radius`` are kept (the
    cells a scan can mark)."""
    key = (float(radius), int(rays))
    got = _RAY_TABLES.get(key)
    if got is not None:
        return got
    r = int(np.ceil(radius - 1e-9))
    ts = np.arange(0.05, radius + 0.5, 0.05)
    per_ray = []
    for a in 2 * np.pi * (np.arange(rays) + 0.5) / rays:
        di = np.floor(0.5 + ts * np.sin(a)).astype(int)
        dj = np.floor(0.5 + ts * np.cos(a)).astype(int)
        seq: list[tuple[int, int]] = []
        for c in zip(di.tolist(), dj.tolist(), strict=True):
            if c[0] * c[0] + c[1] * c[1] > radius * radius + 1e-9:
                break  # the first cell whose centre is out of range ends the ray
            if c != (0, 0) and (not seq or seq[-1] != c):
                seq.append(c)
        per_ray.append(seq)
    steps = max(len(s) for s in per_ray)
    off = np.zeros((rays, steps, 2), dtype=np.int64)
    valid = np.zeros((rays, steps), dtype=bool)
    for k, s in enumerate(per_ray):
        if s:
            off[k, : len(s)] = s
            valid[k, : len(s)] = True
    widx = ((off[..., 0] + r) * (2 * r + 1) + off[..., 1] + r).ravel()
    entries = np.flatnonzero(valid.ravel())
    entries = entries[np.argsort(widx[entries], kind="stable")]
    runs = np.flatnonzero(np.r_[True, np.diff(widx[entries]) > 0])
    out = (off, valid, entries, runs, r)
    _RAY_TABLES[key] = out
    return out


def visible_unknown(state: np.ndarray, cells: np.ndarray, radius: float,
                    rays: int = 64) -> np.ndarray:
    """(n,) int32: for each cell of ``cells`` (n, 2), the unknown cells a LiDAR scan from its
    centre would see on the current map ``state`` (-1 unknown, 0 free, 1 occupied): cells
    whose centre lies within ``radius`` cells, along ``rays`` rays, each ray stopped by the
    first occupied cell (the map border counts as occupied); unknown cells are taken as
    transparent, the optimistic guess. Each cell counted once however many rays reach it.
    Unlike ``unknown_within`` it counts neither the unknown insides of obstacles nor the
    shadows behind known ones."""
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    n = len(cells)
    if n == 0:
        return np.zeros(0, dtype=np.int32)
    off, valid, entries, runs, r = _ray_table(radius, rays)
    pad = np.pad(np.asarray(state), r + 1, constant_values=1)
    w = pad.shape[1]
    flat = (cells[:, 0] + r + 1) * w + cells[:, 1] + r + 1
    v = pad.ravel()[flat[:, None, None] + (off[..., 0] * w + off[..., 1])[None]]
    blocked = np.logical_or.accumulate((v == 1) | ~valid[None], axis=2)
    seen = (~blocked & (v == -1)).reshape(n, -1)[:, entries].view(np.uint8)
    return np.count_nonzero(np.maximum.reduceat(seen, runs, axis=1), axis=1).astype(np.int32)
