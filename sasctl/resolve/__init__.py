"""L3a: the deterministic cascade of Algorithm 1 (Steps 0-6), negation and exclusion, node refs."""
