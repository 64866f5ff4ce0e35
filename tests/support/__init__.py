"""Helpers shared by the tests: random problems and diagrams, and an independent solver."""
