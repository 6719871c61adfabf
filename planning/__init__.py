"""Task decomposition, grasp planning, arm motion planning, base navigation and timing.

Planners take numpy arrays, point clouds and plain dataclasses; they never import `systems`.
"""
