"""The object model (paper 3.3): a mesh as surface samples in a tree, with their curvature.

``model`` (loading and cleaning the mesh, the samples, normals, curvature scores, sharp
edges, the tree per tip radius), ``outer_surface`` (which samples a fingertip can reach
from outside). May import ``base``.
"""
