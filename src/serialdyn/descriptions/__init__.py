"""Descriptions: what a user writes (planar arms, DH tables, URDF, chain files) turned into
one immutable, validated ``Chain``.

May import: serialdyn.errors, serialdyn.geometry.
"""
