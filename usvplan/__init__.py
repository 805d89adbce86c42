"""usvplan: maritime search route planning for unmanned surface vehicles.

Reads charts (vector coastlines, raster charts, S-57 ENCs) and a search
polygon, builds a binary grid world in a local metric CRS and plans a
parallel-track search swept with an improved Bug obstacle avoider, after
Wang, Yin & Jing, J. Mar. Sci. Eng. 2023, 11, 2320.

Layout: :mod:`usvplan.io` reads and writes files; everything else works in
metres on numpy arrays and shapely geometries and never prints;
:mod:`usvplan.cli` is the command line.
"""

__version__ = "0.1.0"
