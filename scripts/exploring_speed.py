"""Prints the grid world's exploring-phase env steps/s as JSON, on this checkout or on 7b07189.

Works on both package layouts (``trailblaze.policy`` now, ``policy`` at 7b07189), so the two
can be run side by side with their own PYTHONPATH in one sitting (docs/BENCHMARKS.md).

Run: ``python scripts/exploring_speed.py [paper|trailblaze] [EPISODES]``
"""

from __future__ import annotations

import json
import sys

try:  # 7b07189 first: an installed ``trailblaze`` elsewhere must not stand in for it
    from policy.benchmarks import grid_env_steps_per_s
except ImportError:
    from trailblaze.policy.evaluation.benchmarks import grid_env_steps_per_s


def main(argv: list[str]) -> None:
    obs = argv[0] if argv else "paper"
    episodes = int(argv[1]) if len(argv) > 1 else 3
    rate = grid_env_steps_per_s(episodes, True, observation=obs)
    src = sys.modules[grid_env_steps_per_s.__module__].__file__
    print(json.dumps({"observation": obs, "exploring_steps_per_s": round(rate), "code": src}))


if __name__ == "__main__":
    main(sys.argv[1:])
