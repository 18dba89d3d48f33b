import sys

from cpgjax.cli import main

sys.exit(main())
