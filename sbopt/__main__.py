import sys

from sbopt.cli.main import main

sys.exit(main())
