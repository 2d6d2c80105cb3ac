"""ROBOPT: computer-aided design of high-speed, high-precision planar robot arms.

Internal units are those of the design file (``ft-slug-s`` as in the thesis, or
``m-kg-s``); angles are radians and *absolute* (each link's angle from +x)
everywhere inside the package.  Degrees appear only at the edges, in names
that say so (``theta_deg``).
"""

__version__ = "0.1.0"
