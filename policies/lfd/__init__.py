"""The paper's agent: trajectory transfer by non-rigid registration, with nearest-neighbour lookup."""

from policies.lfd.agent import AgentSettings, ObjectOutOfView, SegmentDecision, TrajectoryTransferAgent

__all__ = ["AgentSettings", "ObjectOutOfView", "SegmentDecision", "TrajectoryTransferAgent"]
