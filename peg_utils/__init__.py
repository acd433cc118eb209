"""peg_utils: the PeGLearn method core and one subpackage per experiment of the paper (docs/design.md)."""

__version__ = "0.1.0"
