"""Procedural Assistance Memory (PAM): a household robot that helps before it is asked."""

__version__ = "0.1.0"
