"""``trailblaze export``: a learned policy as one ONNX file, for a robot-side runtime."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from trailblaze.console import logger
from trailblaze.policy.explorers.names import LEARNED
from trailblaze.sim.errors import InputError

log = logger(__name__)

HELP = "export a learned policy (sga, sga-paper, gnn-tour, a checkpoint) to ONNX"
EXAMPLES = """\
examples:
  trailblaze export sga --out sga.onnx                   the shipped policy
  trailblaze export runs/sga/best.pt --out best.onnx     a checkpoint of trailblaze train
  trailblaze run quick --explorer sga.onnx --greedy      run the exported file itself
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "export", help=HELP,
        description="Write the policy and critic of a learned explorer as one ONNX model: the "
        "unpadded exploration graph in (x, edge_index, edge_attr, action_mask; any node and "
        "edge count), the 9 move logits and the state value out, with the observation "
        "contract in its metadata, and beside it MODEL.vectors.npz: a few real observations "
        "(the ONNX inputs by name, the map and pose they come from) and their expected "
        "logits. docs/ONNX.md says how a robot rebuilds the observation.",
        epilog=EXAMPLES, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("explorer", metavar="EXPLORER",
                   help=f"{' | '.join(LEARNED)} | a checkpoint path (*.pt)")
    p.add_argument("--out", type=Path, required=True, metavar="MODEL.onnx",
                   help="the ONNX file to write (and MODEL.vectors.npz beside it)")
    return p


def source(explorer: str) -> Path:
    """The checkpoint file of ``explorer``; ``InputError`` for anything else."""
    from trailblaze.resources import CHECKPOINT_DIR

    if explorer in LEARNED:
        return CHECKPOINT_DIR / f"{explorer}.pt"
    if explorer.endswith(".pt") or "/" in explorer:
        if not Path(explorer).is_file():
            raise InputError("no such checkpoint file", file=explorer, field="EXPLORER")
        return Path(explorer)
    raise InputError(f"cannot export {explorer!r}: only learned policies have a network; "
                     f"allowed: {', '.join(LEARNED)}, or a checkpoint path (*.pt)",
                     field="EXPLORER")


def run(args: argparse.Namespace) -> int:
    path = source(args.explorer)
    if args.out.suffix != ".onnx":
        raise InputError(f"must end in .onnx, got {str(args.out)!r}", field="--out")
    try:
        import onnx  # noqa: F401 - the exporter needs it
    except ImportError:
        raise InputError("exporting needs the onnx package (pip install 'trailblaze[onnx]')",
                         field="--out") from None
    import torch

    from trailblaze import __version__
    from trailblaze.policy.model.checkpoints import CheckpointError, load_checkpoint
    from trailblaze.policy.model.onnx_export import export_onnx

    torch.set_num_threads(1)
    try:
        ac, meta = load_checkpoint(path)
    except CheckpointError as err:
        raise InputError(str(err), field="EXPLORER") from None
    out = export_onnx(ac, meta, path, args.out, __version__)
    log.debug("exported %s (%s observation) to %s", path.name, meta.get("observation", "paper"),
             out)
    print(f"{out} ({out.stat().st_size / 1024:.1f} KiB)")
    from trailblaze.policy.learn.vectors import vectors_path, write_vectors
    from trailblaze.policy.model.onnx_export import sha256_file

    vec = write_vectors(ac, meta, sha256_file(path), vectors_path(out))
    print(f"{vec} (test vectors: real observations and their logits; docs/ONNX.md)")
    return 0
