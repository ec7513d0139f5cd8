"""bt-exec: an adaptive task executive for home-service robots."""

__version__ = "0.1.0"
