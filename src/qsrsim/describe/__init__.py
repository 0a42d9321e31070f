"""Step 1: describe the example simulation in ASP (S_init, S_goal).

``schema`` turns measured states into facts, ``vocabulary`` names the
encodings and predicates of ``logic/``, ``example`` runs and describes the
example.
"""

from qsrsim.describe.example import (
    Description,
    conjunction,
    describe,
    example_facts,
    holds_by_state,
    run_example,
)

__all__ = ["Description", "conjunction", "describe", "example_facts", "holds_by_state",
           "run_example"]
