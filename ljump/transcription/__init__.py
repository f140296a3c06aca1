"""Generic NLP layer: a named-term problem builder and phase transcriptions (no long-jump logic)."""
