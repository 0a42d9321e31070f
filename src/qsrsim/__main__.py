import sys

from qsrsim.cli import main

sys.exit(main())
