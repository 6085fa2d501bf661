"""Checkpoints: plain tensors (loaded weights-only) beside JSON metadata; ``CheckpointError``.

``save_checkpoint(ac, meta, path)`` writes ``path`` (a state dict of tensors, nothing else)
and ``path.with_suffix('.json')`` (the metadata: network config, observation, reward, ...).
``load_checkpoint`` refuses, with one line, anything else: a pickle that would run code, a
file torch did not write, missing or bad metadata, wrong parameter names or shapes.
"""

from __future__ import annotations

import json
import re
import warnings
import zipfile
from pathlib import Path

import torch

from trailblaze.policy.graph import OBSERVATIONS
from trailblaze.policy.model.networks import ActorCritic, NetConfig

CHECKPOINT_FORMAT = 1
"""Version of the layout above, recorded in the metadata."""


class CheckpointError(ValueError):
    """A file that is not a Trailblaze checkpoint of the expected shapes; ``str`` is one line."""


def save_checkpoint(ac: ActorCritic, meta: dict, path: Path) -> None:
    """``path`` (plain tensors) and ``path.with_suffix('.json')`` (metadata)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.detach().clone().contiguous() for k, v in ac.state_dict().items()}, path)
    path.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")


def _not_a_checkpoint(path: Path) -> CheckpointError:
    hint = ""
    if path.suffix != ".pt" and path.with_suffix(".pt").is_file():
        hint = f"; did you mean {path.with_suffix('.pt')}?"
    return CheckpointError(f"{path}: not a Trailblaze checkpoint (expected a .pt file written "
                           f"by trailblaze train, with its .json metadata beside it{hint})")


def _load_tensors(path: Path) -> dict:
    try:
        with warnings.catch_warnings():  # the refusal below is the one message a user needs
            warnings.simplefilter("ignore")
            return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # the weights-only unpickler refuses anything but tensors
        text = str(exc)
        found = re.search(r"unsupported (?:GLOBAL )?([\w.]+)", text, re.I)
        if found:
            reason = f"it holds {found.group(1)}, which would run code when loaded: refused"
        elif "Weights only load failed" in text:
            reason = "it holds Python objects besides tensors: refused"
        else:
            reason = next((ln.strip() for ln in text.splitlines() if ln.strip()),
                          type(exc).__name__)
        raise CheckpointError(f"{path}: not a plain-tensor checkpoint ({reason})") from None


def load_checkpoint(path: str | Path) -> tuple[ActorCritic, dict]:
    """The actor-critic and metadata of a checkpoint; ``CheckpointError`` if unsafe or wrong."""
    path = Path(path)
    meta_path = path.with_suffix(".json")
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    if path.suffix == ".json" or not zipfile.is_zipfile(path):  # torch.save writes a zip
        raise _not_a_checkpoint(path)
    if not meta_path.is_file():
        raise CheckpointError(f"{meta_path}: metadata file missing beside the checkpoint")
    try:
        meta = json.loads(meta_path.read_text())
        net = NetConfig(**meta["net"])
    except (ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{meta_path}: bad metadata ({exc})") from None
    if meta.get("observation", "paper") not in OBSERVATIONS:
        raise CheckpointError(f"{meta_path}: bad metadata (observation must be one of "
                              f"{', '.join(OBSERVATIONS)}; got {meta.get('observation')!r})")
    state = _load_tensors(path)
    if not isinstance(state, dict) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise CheckpointError(f"{path}: expected a dict of named tensors")
    ac = ActorCritic(net)
    expected = ac.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise CheckpointError(
            f"{path}: parameter names do not match the network (missing {missing[:3]}, "
            f"unexpected {unexpected[:3]})"
        )
    for k, v in expected.items():
        if tuple(state[k].shape) != tuple(v.shape):
            raise CheckpointError(
                f"{path}: {k} has shape {tuple(state[k].shape)}, expected {tuple(v.shape)}"
            )
    ac.load_state_dict(state)
    ac.eval()
    return ac, meta
