"""An exported policy (``trailblaze export``) as an ``Explorer``, run by onnxruntime, no torch.

The graph is built exactly as ``GNNExplorer`` builds it (``policy.graph.builders``, observation
kind, frontier cap and window from the model's metadata), fed unpadded (docs/ONNX.md), and the
move is drawn from the softmax of the logits with the episode's generator, or taken greedily.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from trailblaze.policy.explorers.base import AgentView, GraphPolicyExplorer
from trailblaze.policy.graph import OBSERVATIONS
from trailblaze.policy.graph.builders import graph_builder
from trailblaze.policy.graph.paper import ExplorationGraph, MapContext

REQUIRED = ("trailblaze.format", "observation", "k", "max_frontiers")
"""``metadata_props`` every exported Trailblaze policy carries (``policy.model.onnx_export``)."""


def onnx_inputs(graph: ExplorationGraph) -> dict[str, np.ndarray]:
    """The exported policy's inputs by name (docs/ONNX.md) of one unpadded exploration graph
    (a graph builder's ``graph``): ``x`` float32, ``edge_index`` int64, ``edge_attr`` float32,
    ``action_mask`` float32 (1.0 where the move is feasible)."""
    return {"x": np.ascontiguousarray(graph.x, dtype=np.float32),
            "edge_index": np.ascontiguousarray(graph.edge_index, dtype=np.int64),
            "edge_attr": np.ascontiguousarray(graph.edge_attr, dtype=np.float32),
            "action_mask": np.asarray(graph.feasible, dtype=np.float32)}


def build_observation(state: np.ndarray, cell: tuple[int, int],
                      visits: np.ndarray | None = None, *, observation: str = "trailblaze",
                      max_frontiers: int = 256, k: int = 3,
                      feasible: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The ONNX inputs (``x``, ``edge_index``, ``edge_attr``, ``action_mask``) of a map and a
    pose: ``state`` the tri-state map in the policy's cells as navigation sees it (-1 / 0 / 1,
    cells a body cannot stand in marked 1), ``cell`` the robot's (row, column), ``visits``
    decisions taken at each cell so far, this one included (None: only this one);
    ``observation``, ``max_frontiers`` and ``k`` as the model's metadata says; ``feasible``
    (9,) bool the moves the safety filter allows (with the body checks: ``Planner.context``),
    None: the grid rules on ``state`` alone (``feasible_actions``). The
    graph the explorers build (``policy/graph``), so a robot feeding these inputs to the
    exported model gets the logits the validated policy computes."""
    s = np.asarray(state, dtype=np.int8)
    cell = (int(cell[0]), int(cell[1]))
    if visits is None:
        visits = np.zeros(s.shape, dtype=np.int32)
        visits[cell] = 1
    builder = graph_builder(observation, max_frontiers, k)
    ctx = MapContext.build(s, cell, k)
    if feasible is not None:
        ctx.feasible = np.asarray(feasible, dtype=bool).copy()
    return onnx_inputs(builder.graph(ctx, np.asarray(visits, dtype=np.int32)))


class OnnxModelError(ValueError):
    """A file that is not an exported Trailblaze policy; ``str`` is one line."""


def _session(path: Path):
    try:
        import onnxruntime as ort  # deferred: only ONNX explorers need it
    except ImportError:
        raise OnnxModelError(f"{path}: running an ONNX policy needs onnxruntime "
                             "(pip install 'trailblaze[onnx]')") from None
    if not path.is_file():
        raise OnnxModelError(f"{path}: no such ONNX file")
    opts = ort.SessionOptions()
    # One small graph per decision: extra threads only contend (as torch in sim.episode.build).
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.log_severity_level = 3
    try:
        return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own types for a bad file
        text = str(exc)
        if "INVALID_PROTOBUF" in text or "Protobuf parsing failed" in text:
            raise OnnxModelError(f"{path}: not an ONNX file (protobuf parsing failed)") from None
        first = next((ln.strip() for ln in text.splitlines() if ln.strip()), type(exc).__name__)
        raise OnnxModelError(f"{path}: not a loadable ONNX model ({first[:160]})") from None


def read_policy(path: str | Path):
    """(onnxruntime session, metadata dict) of an exported policy; ``OnnxModelError`` else."""
    path = Path(path)
    sess = _session(path)
    meta = dict(sess.get_modelmeta().custom_metadata_map)
    missing = [k for k in REQUIRED if k not in meta]
    names = [i.name for i in sess.get_inputs()]
    if missing or names != ["x", "edge_index", "edge_attr", "action_mask"]:
        raise OnnxModelError(
            f"{path}: not a Trailblaze policy (metadata_props {', '.join(REQUIRED)} and inputs "
            f"x, edge_index, edge_attr, action_mask expected; got inputs {', '.join(names)})")
    if meta["observation"] not in OBSERVATIONS:
        raise OnnxModelError(f"{path}: metadata observation must be one of "
                             f"{', '.join(OBSERVATIONS)}; got {meta['observation']!r}")
    return sess, meta


class OnnxExplorer(GraphPolicyExplorer):
    """Samples a move from an exported policy's softmax (seeded by ``reset``), or its mode.

    After each ``act``: ``last_probs`` (9,) action probabilities, ``last_value`` the critic's
    value. ``checkpoint_path`` is the .onnx file (the run summary's checkpoint identity).
    """

    def __init__(self, path: str | Path, greedy: bool = False, name: str | None = None) -> None:
        self.checkpoint_path = Path(path)
        self.session, self.meta = read_policy(self.checkpoint_path)
        self.name = name or self.checkpoint_path.stem
        self.greedy = bool(greedy)
        self.observation_kind = self.meta["observation"]
        self.builder = graph_builder(self.observation_kind, int(self.meta["max_frontiers"]),
                                     int(self.meta["k"]))
        self.rng = np.random.default_rng(0)
        self.last_probs: np.ndarray | None = None
        self.last_value: float | None = None

    def evaluate(self, g: ExplorationGraph) -> tuple[np.ndarray, float]:
        """(logits (9,) float32, value) of one unpadded graph."""
        logits, value = self.session.run(None, onnx_inputs(g))
        return logits, float(value[0])

    def _probs(self, g: ExplorationGraph) -> np.ndarray:
        logits, self.last_value = self.evaluate(g)
        z = logits.astype(np.float64)
        e = np.exp(z - z.max())
        return e / e.sum()

    def act(self, view: AgentView) -> int:
        self.last_probs = self._probs(self._graph(view))
        return self._choose(self.last_probs)

    def act_batch(self, views: list[AgentView]) -> list[int]:
        """One move per view, drawn in order from the one generator (as ``GNNExplorer``)."""
        return [self.act(v) for v in views]
