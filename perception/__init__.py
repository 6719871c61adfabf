"""Perception: Afford-X, the procedural object library, the knowledge base, datasets, mapping."""
