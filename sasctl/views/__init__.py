"""Renderers: turn a command's result object into terminal, JSON, CSV or Markdown output."""
