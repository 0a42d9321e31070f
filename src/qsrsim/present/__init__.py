"""Presentation: rerun recordings, renders of states, Markdown reports."""
