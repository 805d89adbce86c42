"""The order in which the search clusters are sailed.

The chart-aware planner cuts the water into clusters (boustrophedon cells,
coast passes), each of which can be sailed in a few ways ("variants", an
entry and an exit endpoint). :func:`usvplan.order.tour.solve` chooses the
order of the clusters and one variant each, so that the transits between
them are short: an open generalised travelling salesman path from the start.
"""

from usvplan.order.tour import Tour, TourProblem, solve, tour_cost

__all__ = ["Tour", "TourProblem", "solve", "tour_cost"]
