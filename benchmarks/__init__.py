"""Experiments, leaderboard and speed measurements for lfd-env (console script ``lfd-bench``)."""
