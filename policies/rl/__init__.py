"""Reinforcement-learning baselines with stable-baselines3 (the optional extra ``rl``).

- :mod:`.features`: a PointNet feature extractor for the point-cloud observation;
- :class:`SB3Policy`: a trained model as a policy of the suite's protocol (``lfd-bench evaluate
  --policy policies.rl:SB3Policy --policy-kwargs '{"path": ...}'``).

Training runs are made by ``lfd-bench rl train`` (:mod:`benchmarks.rl`).
"""

from policies.rl.policy import SB3Policy, SB3StatePolicy

__all__ = ["SB3Policy", "SB3StatePolicy"]
