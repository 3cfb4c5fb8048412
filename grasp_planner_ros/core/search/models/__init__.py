"""The hand's models for the contact search, built once per hand and object.

``workspace`` (each finger's sphere set, Algorithm 1, and reach map),
``workspace_cache`` (both cached by content), ``sweeps`` (one-motor fingers' closing
sweeps as first-touch maps), ``collision`` (the hand against the object and itself,
in C++ through coal). May import ``base``, ``lists``, ``hand``, ``objects``, ``quality``.
"""
