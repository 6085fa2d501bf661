"""The trained GATv2 policy as an ``Explorer``: graph from the agent's view, move from the net."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from trailblaze.policy.explorers.base import AgentView, GraphPolicyExplorer
from trailblaze.policy.graph.builders import builder_for
from trailblaze.policy.graph.paper import ExplorationGraph
from trailblaze.policy.model.checkpoints import load_checkpoint
from trailblaze.policy.model.infer import CompactGraph, NumpyPolicy, softmax
from trailblaze.policy.model.networks import ActorCritic, to_batch
from trailblaze.resources import CHECKPOINT_DIR


def shipped_checkpoint(name: str) -> Path | None:
    """The shipped checkpoint of a learned explorer's name (``registry.LEARNED``); None for a
    path (or a bare name that is a file here).

    A name is the file stem in ``CHECKPOINT_DIR``; the registry holds the list of names (it
    imports this module, so this module does not import it)."""
    if not name or Path(name).name != name or Path(name).suffix:
        return None
    path = CHECKPOINT_DIR / f"{name}.pt"
    return path if path.is_file() or not Path(name).exists() else None


class GNNExplorer(GraphPolicyExplorer):
    """Samples a_pi from the policy's Categorical (seeded by ``reset``), or takes its mode.

    After each ``act``: ``last_probs`` (9,) action probabilities and ``last_attention``, a
    list with one ``(edge_index (2, E), alpha (E, heads))`` per GATv2 layer of the policy, in
    the node indices of the observation (self-loops included).
    """

    def __init__(self, ac: ActorCritic, meta: dict, name: str = "sga", greedy: bool = False,
                 device: str = "cpu") -> None:
        self.ac = ac.to(device).eval()
        self.meta = meta
        self.name = name
        self.greedy = bool(greedy)
        self.device = torch.device(device)
        self.builder = builder_for(meta)
        self.rng = np.random.default_rng(0)
        self.last_probs: np.ndarray | None = None
        self.last_attention: list[tuple[np.ndarray, np.ndarray]] = []
        # Decisions on the CPU run the same network in numpy (policy.model.infer): a forward pass
        # over one small graph is mostly operator overhead in eager torch.
        self.fast = NumpyPolicy(self.ac.policy) if self.device.type == "cpu" else None

    def _obs(self, view: AgentView) -> dict[str, np.ndarray]:
        """The padded observation the network was trained on."""
        return self.builder.pad(self._graph(view))

    def _probs(self, graphs: list[ExplorationGraph], attention: bool) -> np.ndarray:
        if self.fast is not None:
            logits, att = self.fast.logits(CompactGraph.from_graphs(graphs), attention)
            if attention:
                self.last_attention = att
            return softmax(logits)
        return self._probs_torch([self.builder.pad(g) for g in graphs], attention)

    @torch.no_grad()
    def _probs_torch(self, obs: list[dict[str, np.ndarray]], attention: bool) -> np.ndarray:
        batch = {
            k: torch.as_tensor(np.stack([o[k] for o in obs]), device=self.device) for k in obs[0]
        }
        g = to_batch(batch)
        logits, att = self.ac.policy(g, attention=attention)
        if attention:
            self.last_attention = [(ei.cpu().numpy(), a.cpu().numpy()) for ei, a in att]
        return torch.softmax(logits.double(), dim=1).cpu().numpy()

    def act(self, view: AgentView) -> int:
        p = self._probs([self._graph(view)], attention=True)[0]
        self.last_probs = p
        return self._choose(p)

    def act_batch(self, views: list[AgentView]) -> list[int]:
        """One move per view in one forward pass (attention is not kept)."""
        if not views:
            return []
        p = self._probs([self._graph(v) for v in views], attention=False)
        self.last_probs = p[-1]
        return [self._choose(row) for row in p]


def load_gnn_explorer(name_or_path: str | Path, greedy: bool = False, device: str = "cpu",
                      **kw) -> GNNExplorer:
    """``sga`` or ``sga-paper`` (shipped checkpoints), or a path to ``*.pt`` + ``*.json``."""
    key = str(name_or_path)
    shipped = shipped_checkpoint(key)
    path = shipped or Path(key)
    name = key if shipped else path.stem
    ac, meta = load_checkpoint(path)
    return GNNExplorer(ac, meta, name=kw.pop("name", name), greedy=greedy, device=device)
