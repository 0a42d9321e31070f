"""Step 3: the N-Bins classifier and its results (sVal, SValLim, worst),
written as ASP facts and a JSON twin."""
