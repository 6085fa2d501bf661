"""Open-path travelling-salesman order from a start node, by OR-Tools' routing solver.

The tour planner (``tour``) and the omniscient reference (``oracle``) both order their goals
with this one call: a path that starts at node 0, visits every other node once and ends
wherever it is cheapest (a dummy end node that every node reaches at cost 0). OR-Tools finds a
first solution by cheapest arc and improves it by greedy-descent local search (2-opt,
relocate, exchange, ...) to a local optimum: no time limit, so the same matrix always gives
the same order. Optionally a node may be dropped at a penalty (``penalties``), OR-Tools'
disjunctions: a prize-collecting path that skips goals whose prize does not pay the detour.
"""

from __future__ import annotations

import numpy as np

_BIG = 10**7
"""Arc cost standing for "unreachable" (more than any path on a grid world)."""


def open_path(dist: np.ndarray, penalties: np.ndarray | None = None) -> list[int]:
    """Visiting order of nodes 1..n-1 (a list of indices, node 0 excluded) of the cheapest
    open path from node 0 that OR-Tools' local search finds over the (n, n) integer
    ``dist`` (asymmetric allowed; negative = unreachable). With ``penalties`` (n,) ints, node
    k >= 1 may be left out of the path at cost ``penalties[k]``; left-out nodes are not in
    the list."""
    dist = np.asarray(dist)
    n = len(dist)
    if n <= 1:
        return []
    if n == 2 and penalties is None:
        return [1]
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2  # deferred: heavy

    m = np.zeros((n + 1, n + 1), dtype=np.int64)
    m[:n, :n] = np.where(dist < 0, _BIG, dist)
    np.fill_diagonal(m, 0)
    manager = pywrapcp.RoutingIndexManager(n + 1, 1, [0], [n])
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitMatrix(m.tolist())
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    if penalties is not None:
        for k in range(1, n):
            routing.AddDisjunction([manager.NodeToIndex(k)], int(penalties[k]))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT)
    sol = routing.SolveWithParameters(params)
    if sol is None:  # pragma: no cover - every instance here is feasible (a path always exists)
        return list(range(1, n))
    order = []
    i = sol.Value(routing.NextVar(routing.Start(0)))
    while not routing.IsEnd(i):
        order.append(manager.IndexToNode(i))
        i = sol.Value(routing.NextVar(i))
    return order


def path_cost(dist: np.ndarray, order: list[int]) -> int:
    """Cost of the open path 0 -> order[0] -> order[1] -> ... over ``dist``."""
    nodes = [0, *order]
    return int(sum(dist[a, b] for a, b in zip(nodes[:-1], nodes[1:], strict=True)))
