import sys

from lit_meshwm.cli import main

sys.exit(main())
