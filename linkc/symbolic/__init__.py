"""linkc.symbolic."""
