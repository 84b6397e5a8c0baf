"""C: standalone C99 for controllers, emitted from the mechanics' SX (codegen) by a
statement emitter of its own (statements).

May import: serialdyn.errors, serialdyn.geometry, serialdyn.descriptions, serialdyn.mechanics.
"""
