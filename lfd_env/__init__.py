"""lfd-env: a simulated PR2 learning manipulation from demonstrations by non-rigid registration.

``import lfd_env`` registers every task id that works end to end with Gymnasium.
"""

__version__ = "0.1.0"
