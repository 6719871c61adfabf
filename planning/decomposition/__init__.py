"""Task decomposition: a composite goal -> ordered verb-pronoun sub-tasks with goal places.

Two backends share one interface (``decompose`` / ``decompose_detailed``): the scripted goal
library matched with sentence embeddings, and an OpenAI-compatible LLM with validation,
retries and a scripted fallback.
"""

from planning.decomposition.factory import make_llm_backend, make_scripted_backend
from planning.decomposition.goal_library import (
    Goal, GoalLibrary, GoalLibraryError, check_against_knowledge_base, load_goal_library,
)
from planning.decomposition.llm import LlmBackend
from perception.llm_client import ChatClient, LlmRequestError
from planning.decomposition.scripted import ScriptedBackend
from planning.decomposition.subtask import (
    Decomposer, DecompositionError, DecompositionResult, FurniturePiece, GoalNotMatched,
    SceneSummary, SubTask,
)
from planning.decomposition.validation import subtask_form_problem, validate_subtasks

__all__ = [
    "ChatClient", "Decomposer", "DecompositionError", "DecompositionResult", "FurniturePiece",
    "Goal", "GoalLibrary", "GoalLibraryError", "GoalNotMatched", "LlmBackend", "LlmRequestError",
    "SceneSummary", "ScriptedBackend", "SubTask", "check_against_knowledge_base",
    "load_goal_library", "make_llm_backend", "make_scripted_backend", "subtask_form_problem",
    "validate_subtasks",
]
