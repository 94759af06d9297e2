import sys

from semgest.cli import main

sys.exit(main())
