"""mpsflood: a Moving Particle Semi-implicit (MPS) simulator of drift-timber floods at bridges."""

__version__ = "0.1.0"
