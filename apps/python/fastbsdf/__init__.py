"""fastbsdf: BSDFs of complex fenestration systems, in Radiance's and WINDOW 6's XML.

    bsdf = fastbsdf.load("blinds.xml")
    bsdf.eval([[0, 0]], [[180, 0]])          # f in 1/sr, directions (theta, phi) in degrees
    bsdf.dh([[30, 90]]), bsdf.hh("Transmission Front"), bsdf.klems("Reflection Back")
    doc = fastbsdf.generate("blinds.rad", tensortree=4, resolution=5, samples=1000, forward=True)
    doc.write("blinds.xml"); doc.errors; fastbsdf.load(doc)
    fastbsdf.reduce(grid)                    # rttree_reduce of a numpy grid

Directions point away from the surface (Radiance's convention), +Z the room side;
see `bsdfquery --help`. Library errors are ValueError (UsageError, InputError)
with the file:line message; a missing file is FileNotFoundError.
"""
import os as _os

from ._fastbsdf import Bsdf, Document, InputError, UsageError, generate, reduce
from ._fastbsdf import load as _load

__all__ = ["Bsdf", "Document", "InputError", "UsageError", "generate", "load", "reduce"]


def load(source):
    """A Bsdf from an XML file's path, or from a Document that generate() returned."""
    if isinstance(source, Document):
        return source.load()
    return _load(_os.fspath(source))
