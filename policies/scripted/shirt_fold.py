"""A scripted demonstrator that folds the T-shirt of :class:`lfd_env.tasks.shirt.ShirtFoldEnv`.

Three segments, as the paper's demonstration had:

1. ``left_sleeve``: the left gripper pinches the left sleeve's outer edge at (or near) its tip
   (:data:`SLEEVE_PINCH`), carries it on a half ellipse (:func:`fold_arc`) over the shoulder (the
   line from the body's top corner to the armpit) toward its mirror image in that line, lays it
   down and lets go;
2. ``right_sleeve``: the same with the right gripper and sleeve;
3. ``fold_half``: both grippers pinch the hem's corners and carry them on half ellipses onto the
   collar's corners (the body's top corners), and let go.

Every target is read from the cloth's vertices at the segment's start (privileged state).

Measured (``lfd-bench shirt --policy oracle``, layout seeds 1000-1019 of each size, nothing tuned
on them; benchmarks/results/shirt/oracle): S 19/20, M 20/20, L 19/20. The two failures are near
misses of the fold check: a hem corner 0.24 of the body's length from its collar corner (S), a
sleeve tip 0.21 from its target (L). The shipped demonstration is this demonstrator's on the L
shirt, layout seed 50.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from policies.scripted import demonstrates
from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.overhand import OPEN, grip_pose

#: m above the grasp height where a gripper pinches the cloth (the tool point about 1.3 cm above
#: the table: the cloth, 3-4 mm up, lies inside the grasp region, the pads clear of the table).
PINCH = -0.003
#: Gap command (m) of a pinching gripper: closed for the grasp (below
#: ``lfd_env.robot.GRIPPER_CLOSED_BELOW``), but the pads stop at the cloth's two contact radii
#: instead of squeezing its vertex into them (which left the cloth caught on the fingers after
#: they opened, and dragged it off as they left).
CLOSED = 0.006
APPROACH = 0.06  # m above the pinch, where a gripper descends from and retreats to
LAY = 0.012  # m above the pinch height, where the cloth is let go
#: Where a sleeve is pinched on its outer edge: this much of its width from the top (0: its cuff's
#: corner, the sleeve's tip; pinched lower down, a small shirt's tip flopped back and stayed 0.2-0.3
#: of the body's length from its target, session 22).
SLEEVE_PINCH = 0.0
SLEEVE_PADS_ALONG_SHOULDER = 1  # the pads pinching a sleeve close along the shoulder (1) or the fold (0)
RISE = 0.7  # a carried point's arc is this much of half its travel high (see fold_arc)
SLEEVE_SLACK = 0.9  # and lands this much of half its travel beyond the fold line (a sleeve)
HALF_SLACK = 1.0  # (the hem: onto the collar; past it, the right arm's reach ends)
SLEEVE_STEPS, SLEEVE_MOVE = 6, 0.4  # moves of a sleeve's arc, s each
ARC_STEPS, HALF_MOVE = 8, 0.5  # moves of the hem's arc onto the collar, s each


def reflect(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``p`` mirrored (in the xy plane) in the line through ``a`` and ``b``; z kept."""
    d = (b - a)[:2] / np.linalg.norm((b - a)[:2])
    v = p[:2] - a[:2]
    out = p.copy()
    out[:2] = a[:2] + 2 * (v @ d) * d - v
    return out


def fold_arc(p: np.ndarray, target: np.ndarray, rise: float, slack: float, n: int) -> list[tuple[np.ndarray, float]]:
    """``n`` points (xy, height) carrying ``p`` over onto ``target`` on a half ellipse about their
    midpoint (on the fold line): ``rise`` times half their distance high, and on the way down
    ``slack`` times half their distance across (the last point falls short of ``target`` by
    ``1 - slack`` of it). For ``slack, rise <= 1`` the carried point is never farther from the
    fold line than it lay, so the cloth between them is never pulled taut and the rest of the
    shirt is not dragged."""
    c = 0.5 * (p + target)
    r = 0.5 * float(np.linalg.norm((target - p)[:2]))
    out = []
    for t in np.linspace(0.0, 1.0, n + 1)[1:]:
        k = np.cos(np.pi * t)
        xy = c + (k if k >= 0 else slack * k) * (p - c)
        out.append((xy, rise * r * np.sin(np.pi * t)))
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.array([v[0], v[1], 0.0])
    return v / np.linalg.norm(v)


@demonstrates("ShirtFold-v0")
class ShirtFoldDemonstrator(ScriptedDemonstrator):
    """Folds the shirt in three segments (see the module). Needs ``obs_mode="state"``."""

    SEGMENTS = ("left_sleeve", "right_sleeve", "fold_half")
    STATE_KEY = "cloth"
    #: An open gripper's arm reaches a keyframe on another IK branch in joint space: tracking the
    #: straight path instead, the right arm's approach to its sleeve flipped branch mid-way (2.9 rad
    #: of its upper-arm roll within 0.3 s, L shirt, layout seed 0) and was still swinging as it
    #: pinched, yanking the shirt 7 cm.
    JOINT_TRANSIT = 1.0
    #: Keyframes solved from the arm's current joints first (the carries stay on one IK branch).
    LOCAL_IK = True
    #: The motion parameters (``lfd-demos record --params``; defaults: the module's constants).
    PARAMS = {"sleeve_pinch": ((0, 1), "pinch"), "sleeve_slack": ((0, 1), "slack"), "sleeve_rise": ((0, 1), "rise"),
              "half_slack": (2, "slack"), "half_rise": (2, "rise")}

    def __init__(self, env: Any, **params: float) -> None:
        super().__init__(env, **params)
        e = self.env
        v = np.asarray(e.spec_scene.deformable.mesh.vertices)
        p = e.shirt
        top, half = v[:, 0].max(), 0.5 * p.body_width
        near = lambda x, y: int(np.argmin(np.hypot(v[:, 0] - x, v[:, 1] - y)))  # noqa: E731
        armpit_x = top - p.sleeve_width
        ymax = half + p.sleeve_length
        self.idx = {}
        pinch = self.params.get("sleeve_pinch", SLEEVE_PINCH)
        for arm, s in (("left", 1.0), ("right", -1.0)):
            self.idx[arm] = {"sleeve": near(top - pinch * p.sleeve_width, s * ymax), "corner": near(top, s * half),
                             "armpit": near(armpit_x, s * half), "hem": near(v[:, 0].min(), s * half)}

    def _sleeve(self, arm: str, cloth: np.ndarray, rise: float = RISE, slack: float = SLEEVE_SLACK) -> list[Keyframe]:
        i = self.idx[arm]
        p, a, b = cloth[i["sleeve"]], cloth[i["corner"]], cloth[i["armpit"]]
        target = reflect(p, a, b)
        across = _unit(b - a) if SLEEVE_PADS_ALONG_SHOULDER else _unit(target - p)
        arc = [Keyframe({arm: grip_pose(xy, across, PINCH + h)}, {}, SLEEVE_MOVE, d_safe=0.0)
               for xy, h in fold_arc(p, target, rise, slack, SLEEVE_STEPS)]
        end = arc[-1].poses[arm][:3, 3]
        return [
            Keyframe({arm: grip_pose(p, across, APPROACH)}, {arm: OPEN}, 2.0),
            Keyframe({arm: grip_pose(p, across, PINCH)}, {}, 0.8, d_safe=0.0),
            Keyframe({}, {arm: CLOSED}, 0.4, d_safe=0.0),
            *arc[:-1],
            Keyframe({arm: grip_pose(end, across, LAY)}, {}, SLEEVE_MOVE, d_safe=0.0),
            Keyframe({}, {arm: OPEN}, 0.4, d_safe=0.0),
            Keyframe({arm: grip_pose(end, across, APPROACH)}, {}, 0.6),
            Keyframe({arm: READY[arm]}, {}, 1.2),
        ]

    def _half(self, cloth: np.ndarray, rise: float = RISE, slack: float = HALF_SLACK) -> list[Keyframe]:
        hem = {arm: cloth[self.idx[arm]["hem"]] for arm in ("left", "right")}
        to = {arm: cloth[self.idx[arm]["corner"]] for arm in ("left", "right")}
        # the pads close along the fold's direction: closing along the hem, the right arm met the
        # collar's corner with its elbow straight and its IK changed branch while it carried
        line = _unit(to["left"] - hem["left"])
        pose = lambda pts, h: {arm: grip_pose(pts[arm], line, h) for arm in hem}  # noqa: E731
        arcs = {arm: fold_arc(hem[arm], to[arm], rise, slack, ARC_STEPS) for arm in hem}
        arc = [Keyframe({arm: grip_pose(arcs[arm][k][0], line, PINCH + arcs[arm][k][1]) for arm in hem}, {}, HALF_MOVE,
                        d_safe=0.0) for k in range(ARC_STEPS)]
        end = {arm: arcs[arm][-1][0] for arm in hem}
        return [
            Keyframe(pose(hem, APPROACH), {"left": OPEN, "right": OPEN}, 2.0),
            Keyframe(pose(hem, PINCH), {}, 0.8, d_safe=0.0),
            Keyframe({}, {"left": CLOSED, "right": CLOSED}, 0.4, d_safe=0.0),
            *arc[:-1],
            Keyframe(pose(end, LAY), {}, HALF_MOVE, d_safe=0.0),
            Keyframe({}, {"left": OPEN, "right": OPEN}, 0.4, d_safe=0.0),
            Keyframe(pose(end, APPROACH), {}, 0.6),
            Keyframe(dict(READY), {}, 1.5),
        ]

    def keyframes(self, k: int, cloth: np.ndarray) -> list[Keyframe]:
        """Gripper keyframes of segment ``k`` from the cloth's vertices (base frame)."""
        kw = {name: v for name, v in self.segment_kwargs(k).items() if name != "pinch"}  # the pinch: __init__
        return (self._sleeve("left", cloth, **kw) if k == 0 else self._sleeve("right", cloth, **kw) if k == 1
                else self._half(cloth, **kw))
