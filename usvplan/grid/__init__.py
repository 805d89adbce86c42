"""What every stage shares on the grid: its geometry, straight segments, components, dilations, the wall follower.

* :mod:`usvplan.grid.spec`: :class:`~usvplan.grid.spec.GridSpec`, the cells' geometry, and rasterising;
* :mod:`usvplan.grid.line`: the cells a straight segment touches, and whether they are free;
* :mod:`usvplan.grid.components`: the sea of an area, obstacle labels and perimeters;
* :mod:`usvplan.grid.dilate`: exact disk dilations and the band along the grid's edge;
* :mod:`usvplan.grid.follow`: the follow grid, the M-line, hits and the wall follower.
"""
