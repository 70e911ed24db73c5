"""`python -m oos`: the same as the `oos` command."""

import sys

from oos.cli.main import main

sys.exit(main())
