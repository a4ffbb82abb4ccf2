"""Environments: the paper's single-robot field and the two robots joined by a bar."""
