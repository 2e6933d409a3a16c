"""linkc.export."""
