"""Charging stations on SimPy: chargers, queue disciplines, charge models, statistics."""
