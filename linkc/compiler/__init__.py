"""linkc.compiler."""
