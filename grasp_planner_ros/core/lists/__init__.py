"""Grasp lists on disk: the file format, its atomic writes, and the content-keyed caches.

``grasp_list`` (the list format, versioned, read back with checks; atomic writes),
``poses`` (a listed palm pose as a matrix), ``cache`` (lists by cache key),
``array_cache`` (numpy arrays by key: reach maps, convex parts). May import ``base``.
"""
