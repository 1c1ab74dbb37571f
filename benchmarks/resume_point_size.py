"""The size of the envs an SB3 resume point pickles (hympc_train/sb3_resume.py), per level:
what ``hympc-train leaderboard --pack`` carries for an unfinished run. ::

    python benchmarks/resume_point_size.py              # about 2 min (kernel compilation first)
    python benchmarks/resume_point_size.py --envs 64 --levels 1,3

Builds each level's native vector env of ``--envs`` (the leaderboard's 64), flies 3 random
steps and prints ``len(pickle.dumps(env))`` and its zlib-compressed size (what git stores),
against the same env pickled with the gate predictors' replay memories as allocated
(``2 capacity + 64`` rows, the pickle before ``_ReplayMemory.__getstate__``), measured in the
same run, and the ratio.
"""

from __future__ import annotations

import argparse
import pickle
import zlib
from contextlib import contextmanager


@contextmanager
def _as_allocated():
    """Pickle the replay memories whole, as they were pickled before ``__getstate__``."""
    from hympc_env.predictors import _ReplayMemory

    saved = _ReplayMemory.__getstate__
    _ReplayMemory.__getstate__ = lambda self: dict(self.__dict__)  # type: ignore[method-assign]
    try:
        yield
    finally:
        _ReplayMemory.__getstate__ = saved  # type: ignore[method-assign]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--levels", default="1,2,3,4")
    args = parser.parse_args()

    import gymnasium as gym

    import hympc_env  # noqa: F401  (registers the ids)
    from hympc_env.levels import get_level

    print("| level | id | envs | pickled (MB) | zlib (MB) | memories as allocated (MB) | zlib (MB) | ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in (int(x) for x in args.levels.split(",")):
        env_id = get_level(n).env_id
        env = gym.make_vec(env_id, num_envs=args.envs, vectorization_mode="vector_entry_point")
        env.reset(seed=0)
        for _ in range(3):
            env.step(env.action_space.sample())
        now = pickle.dumps(env)
        with _as_allocated():
            before = pickle.dumps(env)
        env.close()
        sizes = [len(b) / 1e6 for b in (now, zlib.compress(now, 6), before, zlib.compress(before, 6))]
        print(
            f"| {n} | {env_id} | {args.envs} | {sizes[0]:.1f} | {sizes[1]:.1f} | {sizes[2]:.1f} | "
            f"{sizes[3]:.1f} | {sizes[2] / sizes[0]:.1f}x |",
            flush=True,
        )


if __name__ == "__main__":
    main()
