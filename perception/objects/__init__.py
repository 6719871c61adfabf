"""Procedural household objects (trimesh) with real-world sizes, masses and colours.

Use :func:`generate_object` to build an :class:`ObjectSpec`; ``systems.object_assets`` turns
one into a Drake SDFormat model.
"""

from perception.objects.library import (
    CATEGORIES,
    UnknownCategoryError,
    category_info,
    generate_object,
    num_variants,
)
from perception.objects.spec import GENERATOR_VERSION, CategoryInfo, ObjectPart, ObjectSpec

__all__ = [
    "CATEGORIES",
    "GENERATOR_VERSION",
    "CategoryInfo",
    "ObjectPart",
    "ObjectSpec",
    "UnknownCategoryError",
    "category_info",
    "generate_object",
    "num_variants",
]
