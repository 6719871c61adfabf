"""The affordance knowledge base: verb-pronoun tasks, their ranked serving categories, splits.

``load_knowledge_base()`` reads ``assets/knowledge/tasks.yaml``; ``KnowledgeBase`` answers
which categories serve a task (and how preferred), the teacher's noun prompt and the student's
pronoun prompt, and the seen / unseen and held-out-category splits. ``producer`` grows the file
with an LLM (``afx kb produce``).
"""

from perception.knowledge.categories import EXPECTED_CATEGORIES, TRIAL_TASKS, noun_phrase
from perception.knowledge.model import SPLIT_SELECTORS, KnowledgeBase, Task, UnknownTaskError
from perception.knowledge.splits import compute_splits
from perception.knowledge.store import DEFAULT_PATH, load_knowledge_base, validate_file
from perception.knowledge.validate import Issue, KnowledgeBaseError

__all__ = [
    "DEFAULT_PATH",
    "EXPECTED_CATEGORIES",
    "SPLIT_SELECTORS",
    "TRIAL_TASKS",
    "Issue",
    "KnowledgeBase",
    "KnowledgeBaseError",
    "Task",
    "UnknownTaskError",
    "compute_splits",
    "load_knowledge_base",
    "noun_phrase",
    "validate_file",
]
