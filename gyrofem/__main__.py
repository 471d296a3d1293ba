"""``python -m gyrofem ...`` is ``gyrofem ...``."""
import sys

from gyrofem.cli.main import console_main

sys.exit(console_main())
