"""The ``rtgrasp`` predictor: a LLaVA-family model that reasons, then writes a pose."""
