"""Afford-X: the affordance model, its losses, noun-pronoun distillation, training, inference, metrics."""
