"""Entry point of ``python3 -m rotorclient`` (see rotorclient.cli)."""
import sys

from .cli import main

sys.exit(main())
