"""The order in which the search clusters are sailed.

The chart-aware planner cuts the water into clusters (boustrophedon cells,
coast passes), each of which can be sailed in a few ways ("variants", an
entry and an exit endpoint). :func:`usvplan.order.tour.solve` chooses the
order of the clusters and one variant each, so that the transits between
them are short: an open generalised travelling salesman path from the start.
Where every cluster is a place or a reversible pair (the layout's lane
stretches and gap points), :func:`usvplan.order.lkh.best_tour` also asks
LKH and keeps the shorter tour; :func:`usvplan.order.tour.extend` starts
the local search from a tour of some of the clusters, for the layout's
later rounds.
"""

from usvplan.order.lkh import best_tour, lkh_tour
from usvplan.order.tour import Tour, TourProblem, extend, solve, tour_cost

__all__ = ["Tour", "TourProblem", "best_tour", "extend", "lkh_tour", "solve", "tour_cost"]
