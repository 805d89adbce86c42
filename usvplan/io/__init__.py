"""File input and output: the only part of usvplan that touches files.

Readers return geometry in the local metric CRS (:mod:`usvplan.crs`);
writers convert back to WGS 84 once.
"""
