"""The classic Bug2 (Lumelsky & Stepanov; the paper's section 2.2.2).

A point vehicle sails the M-line; on meeting an obstacle it follows the
border with the obstacle on its right (it always turns left, Lumelsky's
fixed local direction) and leaves where it meets the M-line again closer to
the goal than the hit point, with the way to the goal open. Coming back to
where it started means the goal cannot be reached.

One addition: the grid's edge is a wall, not an obstacle to go round (the
real obstacle, a coast, goes on beyond it). A follower that meets it goes
back to the hit point and round the other way, sailing the way back too.
"""

from __future__ import annotations

from typing import Literal

from usvplan.avoid.base import Bypass
from usvplan.geometry import XY
from usvplan.grid.follow import FollowGrid, Hit, follow_turning_back


class Bug2:
    """Bug2 on contact with the true free water."""

    name = "bug2"
    clearance: Literal["contact", "safe"] = "contact"

    def bypass(self, hit: Hit, grid: FollowGrid, budget: int) -> Bypass:
        """Follow the border to port until the M-line is met again closer to the goal."""
        cells, tr, hand = follow_turning_back(grid, hit, "right", budget)
        path: list[XY] = [hit.point] + [grid.centre(i) for i in cells]
        if tr.leave_point is not None:
            path.append(tr.leave_point)
        return Bypass(
            path=path,
            leave=tr.leave_point,
            outcome=tr.outcome,
            mode="bug2",
            side="port" if hand == "right" else "starboard",
            steps=len(cells),
            notes=("met the grid's edge and turned back",) if len(cells) > len(tr.cells) else (),
        )
