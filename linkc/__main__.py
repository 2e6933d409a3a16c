"""``python -m linkc``."""

from linkc.cli import main

main()
