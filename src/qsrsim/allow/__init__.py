"""Step 4: ask ``allowed/3`` in ASP, and add it to a PDDL operator."""
