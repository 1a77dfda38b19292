"""Navigation: L3a resolver, text, L3b prompt and VLM clients, contract, robot backends, loop."""
