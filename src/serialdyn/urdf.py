"""URDF serial chains (placeholder: being written for issue 3)."""


def from_urdf(path, tip=None, snap=None):
    raise NotImplementedError("URDF import is being written")
