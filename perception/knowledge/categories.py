"""The object categories the knowledge base may name, and how each reads as a noun phrase.

The list is the object library's target set: the knowledge base is validated against it even
while the procedural library (``perception.objects``) is still growing towards it, so tasks can
be written for categories whose generators land later.
"""

from __future__ import annotations

EXPECTED_CATEGORIES: tuple[str, ...] = (
    "mug", "cup", "bottle", "bowl", "plate", "book", "notebook", "pen", "laptop", "lamp",
    "box", "sponge", "glass", "pitcher", "kettle", "pan", "pot", "spoon", "fork", "knife",
    "spatula", "napkin", "towel", "brush", "pencil_cup", "scissors", "tape", "stapler",
    "keyboard", "mouse", "phone", "remote", "basket", "backpack", "vase", "cushion", "hammer",
    "screwdriver", "toothbrush", "umbrella", "shoulder_bag", "plastic_bag", "paper_cup", "tray",
    "cutting_board", "ruler", "candle",
)

# Nouns that do not take a bare "a"/"an": plural-only or mass nouns get a unit noun instead.
_NOUN_PHRASE_OVERRIDES: dict[str, str] = {
    "scissors": "a pair of scissors",
    "tape": "a roll of tape",
}

_VOWELS = frozenset("aeiou")


def display_name(category: str) -> str:
    """``paper_cup`` -> ``paper cup``: the words a person would use for the category."""
    return category.replace("_", " ")


def noun_phrase(category: str) -> str:
    """The category with its indefinite article ("a mug", "an umbrella", "a pair of scissors")."""
    if category in _NOUN_PHRASE_OVERRIDES:
        return _NOUN_PHRASE_OVERRIDES[category]
    words = display_name(category)
    article = "an" if words[:1] in _VOWELS else "a"
    return f"{article} {words}"


# The Afford-X grasping trials' six tasks with the authors' serving objects mapped onto our
# categories (coffee cup -> mug, water bottle -> bottle, table knife -> knife, teaspoon -> spoon,
# cell phone -> phone, hand / dish towel -> towel). In the knowledge base these take ranks
# 1..k of their task, in this order, and our extra categories follow.
TRIAL_TASKS: dict[str, tuple[str, ...]] = {
    "drink water with something": ("mug", "paper_cup", "bottle"),
    "spread butter with something": ("knife", "spoon", "spatula"),
    "protect items from rain with something": ("umbrella", "plastic_bag", "shoulder_bag"),
    "stream video with something": ("laptop", "phone"),
    "clean electronic screens with something": ("towel",),
    "stir the chocolate with something": ("spoon", "spatula"),
}
