"""L3a: the deterministic cascade of Algorithm 1 and, after it, the semantic step."""
