"""Numeric analyses of compiled linkages: poses, motions, rates."""
