"""linkc.serve: the local page server of ``linkc serve`` (standard library only)."""
