import sys

from irs_lib.cli import main

sys.exit(main())
